"""The maintainability counts of issue 22, read from the source (no import of the package, nothing run).

    python benchmarks/code_metrics.py                 # the counts of this checkout
    python benchmarks/code_metrics.py --root ../main  # of another checkout (e.g. before a change)
    python benchmarks/code_metrics.py --json out.json --no-duplicates

Counts: the largest argument count of a numba-compiled function (``@njit``/``@nb.njit``/``@numba.njit``/``@jit``,
``@intrinsic`` excluded: its first argument is numba's typing context) and those above :data:`MAX_COMPILED_ARGS`;
the longest function (``def`` line to its last line) and those above :data:`MAX_FUNCTION_LINES`; modules above
:data:`MAX_MODULE_LINES`; imports that run upward against :data:`LAYERS` and import cycles between drill_env's
packages (every import, also those inside functions; ``if TYPE_CHECKING:`` blocks excluded: no runtime
dependency; ``if __name__ == "__main__":`` blocks excluded: a script's entry point); duplicate pairs of the package code, drill_env, agents and training (the ``duplicates`` command, when it is
installed; pairs with a side in ``tests/`` or elsewhere are not counted).

``tests/test_code_metrics.py`` enforces the limits for :data:`COVERED` and keeps :data:`NOT_YET_COVERED` listed.
"""

from __future__ import annotations

import argparse
import ast
import json
import shutil
import subprocess
import sys
from collections import defaultdict
from dataclasses import asdict, dataclass, field
from pathlib import Path

MAX_COMPILED_ARGS = 10
MAX_FUNCTION_LINES = 80
MAX_MODULE_LINES = 500

# drill_env's layers, low to high: a module may import from its own layer or below, never above. A top-level
# module (drill_env/x.py) is its own unit, named by its stem.
LAYERS: dict[str, int] = {
    "units": 0,
    "atomicio": 0,
    "cellstore": 0,  # finished grid cells stored atomically (atomicio), keyed by what determines them
    "parallel": 0,
    "data": 0,
    "tables": 0,
    "cliargs": 0,
    "cache": 0,
    "plugins": 0,  # module:Class and entry points (imports nothing of drill_env)
    "drill_env": 0,  # drill_env/__init__.py: registers the env ids (by name) and runs the cache guard only
    "params": 1,
    "render": 1,
    "physics": 2,
    "sensing": 3,
    "rig": 4,
    "estimation": 4,
    "scenario": 5,
    "io": 6,
    "envs": 7,
    "replay": 7,
    "reproduce": 8,
    "suite": 8,  # the task suite: ids, options and references of the envs
    "wrappers": 8,  # the safety-gymnasium step over an env
    "observer_bench": 9,
    "ropbench": 9,
    "demo": 9,
    "docgen": 9,
    "published": 0,  # results JSON -> Markdown; the generators of docgen register into it
    "console": 10,  # the browser console drives envs, observers, replay: an entry point like the CLI
    "cli": 10,
}

# packages whose limits the test enforces: all of SCANNED (tests/test_code_metrics.py checks no module is left out)
COVERED = (
    "drill_env/envs",
    "drill_env/rig",
    "drill_env/sensing",
    "drill_env/estimation",
    "drill_env/physics",
    "drill_env/params",
    "drill_env/reproduce",
    "drill_env/render",
    "drill_env/cli.py",
    "drill_env/demo.py",
    "drill_env/scenario.py",
    "drill_env/cache.py",
    "drill_env/tables.py",
    "drill_env/docgen.py",
    "drill_env/units.py",
    "drill_env/plugins.py",
    "drill_env/suite",
    "drill_env/wrappers.py",
    "training",
    "agents",
    "drill_env/io",
    "drill_env/replay",
    "drill_env/observer_bench",
    "drill_env/console",
    "drill_env/ropbench",
    "drill_env/data",
    "drill_env/__init__.py",
    "drill_env/published.py",
    "drill_env/cellstore.py",
    "drill_env/cliargs.py",
    "drill_env/atomicio.py",
    "drill_env/parallel.py",
)
NOT_YET_COVERED: tuple[str, ...] = ()
SCANNED = ("drill_env", "agents", "training")

_COMPILERS = {"njit", "jit", "generated_jit"}


@dataclass
class Metrics:
    """The counts of one checkout (lists are (where, value) rows, largest first)."""

    compiled_functions: int = 0
    max_compiled_args: tuple[str, int] = ("", 0)
    compiled_over_limit: list[tuple[str, int]] = field(default_factory=list)
    functions: int = 0
    longest_function: tuple[str, int] = ("", 0)
    functions_over_limit: list[tuple[str, int]] = field(default_factory=list)
    modules_over_limit: list[tuple[str, int]] = field(default_factory=list)
    upward_imports: list[tuple[str, str]] = field(default_factory=list)
    cycles: list[list[str]] = field(default_factory=list)
    duplicate_pairs_outside_tests: int | None = None


def _decorator_name(d: ast.expr) -> str:
    if isinstance(d, ast.Call):
        d = d.func
    if isinstance(d, ast.Attribute):
        return d.attr
    if isinstance(d, ast.Name):
        return d.id
    return ""


def _is_compiled(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> bool:
    return any(_decorator_name(d) in _COMPILERS for d in fn.decorator_list)


def _n_args(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    a = fn.args
    return (
        len(a.posonlyargs) + len(a.args) + len(a.kwonlyargs) + (a.vararg is not None) + (a.kwarg is not None)
    )


def _unit(module: str) -> str:
    """The layer unit of a dotted module name: drill_env.<package> or drill_env.<module>."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "drill_env"


def _type_checking_lines(tree: ast.Module) -> set[int]:
    """Lines of ``if TYPE_CHECKING:`` blocks (no runtime dependency) and of ``if __name__ == "__main__":`` blocks
    (a script's entry point: the program, which nothing imports, not the library)."""
    lines: set[int] = set()
    for node in ast.walk(tree):
        test = ast.unparse(node.test) if isinstance(node, ast.If) else ""
        if "TYPE_CHECKING" in test or "__name__ == '__main__'" in test:
            for sub in node.body:
                for n in ast.walk(sub):
                    if hasattr(n, "lineno"):
                        lines.add(n.lineno)
    return lines


def imports_of(path: Path, root: Path) -> list[tuple[str, int]]:
    """drill_env modules imported by ``path`` (absolute and relative imports; not under TYPE_CHECKING)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    skip = _type_checking_lines(tree)
    rel = path.relative_to(root).with_suffix("")
    pkg_parts = list(rel.parts[:-1])  # the package of a module, and of a package's __init__
    out = []
    for node in ast.walk(tree):
        if getattr(node, "lineno", None) in skip:
            continue
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg_parts[: len(pkg_parts) - node.level + 1]
                mod = ".".join([*base, *([node.module] if node.module else [])])
            else:
                mod = node.module or ""
            if mod.startswith("drill_env"):
                if mod == "drill_env":  # from drill_env import x: the sub-module or package x, else a name of
                    for a in node.names:  # drill_env/__init__.py (ENV_IDS)
                        sub = root / "drill_env" / a.name
                        is_unit = sub.is_dir() or sub.with_suffix(".py").is_file()
                        out.append((f"drill_env.{a.name}" if is_unit else "drill_env", node.lineno))
                else:
                    out.append((mod, node.lineno))
        elif isinstance(node, ast.Import):
            out.extend((a.name, node.lineno) for a in node.names if a.name.startswith("drill_env"))
    return out


def _cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one node (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def _files(root: Path, prefixes: tuple[str, ...]) -> list[Path]:
    files: list[Path] = []
    for p in prefixes:
        q = root / p
        if q.is_file():
            files.append(q)
        elif q.is_dir():
            files.extend(sorted(q.rglob("*.py")))
    return files


def duplicate_pairs(root: Path, seconds: int = 120, prefixes: tuple[str, ...] = ("drill_env/", "agents/",
                    "training/")) -> int | None:  # fmt: skip
    """Pairs of the ``duplicates`` command with both sides in the package code (``prefixes``: not tests/, not a
    built docs site), None when the command is not installed."""
    exe = shutil.which("duplicates")
    if exe is None:
        return None
    res = subprocess.run(
        [exe, "--repo", str(root), "--most", "200", "--seconds", str(seconds)],
        capture_output=True,
        text=True,
        check=False,
    )
    rows = [ln.split()[1:4:2] for ln in res.stdout.splitlines() if ln.startswith("D")]
    return sum(1 for a, b in rows if a.startswith(prefixes) and b.startswith(prefixes))


def measure(root: Path, prefixes: tuple[str, ...] = SCANNED, duplicates: bool = True) -> Metrics:
    """The counts of the checkout at ``root`` over the files under ``prefixes``."""
    m = Metrics()
    compiled: list[tuple[str, int]] = []
    lengths: list[tuple[str, int]] = []
    edges: dict[str, set[str]] = defaultdict(set)
    for f in _files(root, prefixes):
        rel = f.relative_to(root).as_posix()
        text = f.read_text(encoding="utf-8")
        n_lines = len(text.splitlines())
        if n_lines > MAX_MODULE_LINES:
            m.modules_over_limit.append((rel, n_lines))
        tree = ast.parse(text)
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                where = f"{rel}:{node.lineno} {node.name}"
                length = (node.end_lineno or node.lineno) - node.lineno + 1
                lengths.append((where, length))
                if _is_compiled(node):
                    compiled.append((where, _n_args(node)))
        if rel.startswith("drill_env/"):
            mod = ".".join(Path(rel).with_suffix("").parts)
            src = _unit(mod.removesuffix(".__init__"))
            for target, line in imports_of(f, root):
                dst = _unit(target)
                if dst == src:
                    continue
                edges[src].add(dst)
                lo, hi = LAYERS.get(src), LAYERS.get(dst)
                if lo is None or hi is None or hi > lo:
                    m.upward_imports.append((f"{rel}:{line}", target))
    m.compiled_functions = len(compiled)
    compiled.sort(key=lambda r: -r[1])
    lengths.sort(key=lambda r: -r[1])
    m.functions = len(lengths)
    if compiled:
        m.max_compiled_args = compiled[0]
    m.compiled_over_limit = [r for r in compiled if r[1] > MAX_COMPILED_ARGS]
    if lengths:
        m.longest_function = lengths[0]
    m.functions_over_limit = [r for r in lengths if r[1] > MAX_FUNCTION_LINES]
    m.modules_over_limit.sort(key=lambda r: -r[1])
    m.cycles = _cycles(edges)
    if duplicates:
        m.duplicate_pairs_outside_tests = duplicate_pairs(root)
    return m


def _print(m: Metrics, title: str) -> None:
    print(f"== {title}")
    print(f"compiled functions: {m.compiled_functions}; most arguments: {m.max_compiled_args[1]} "
          f"({m.max_compiled_args[0]}); over {MAX_COMPILED_ARGS}: {len(m.compiled_over_limit)}")  # fmt: skip
    for where, n in m.compiled_over_limit:
        print(f"    {n:3d}  {where}")
    print(f"functions: {m.functions}; longest: {m.longest_function[1]} lines ({m.longest_function[0]}); "
          f"over {MAX_FUNCTION_LINES} lines: {len(m.functions_over_limit)}")  # fmt: skip
    for where, n in m.functions_over_limit:
        print(f"    {n:4d}  {where}")
    print(f"modules over {MAX_MODULE_LINES} lines: {len(m.modules_over_limit)}")
    for where, n in m.modules_over_limit:
        print(f"    {n:4d}  {where}")
    print(f"upward imports: {len(m.upward_imports)}; package import cycles: {len(m.cycles)}")
    for where, target in m.upward_imports:
        print(f"    {where} -> {target}")
    for comp in m.cycles:
        print(f"    cycle: {' <-> '.join(comp)}")
    d = m.duplicate_pairs_outside_tests
    print(
        f"duplicate pairs in drill_env, agents, training: {'n/a (duplicates not installed)' if d is None else d}"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="print issue 22's code counts of a checkout")
    ap.add_argument("--root", type=Path, default=Path(__file__).resolve().parents[1], help="the checkout")
    ap.add_argument("--covered", action="store_true", help="only the packages the limits cover (COVERED)")
    ap.add_argument("--no-duplicates", action="store_true", help="skip the duplicates command (slow)")
    ap.add_argument("--json", type=Path, default=None, help="also write the counts as JSON")
    args = ap.parse_args(argv)
    prefixes = COVERED if args.covered else SCANNED
    m = measure(args.root.resolve(), prefixes, duplicates=not args.no_duplicates)
    _print(m, f"{args.root} ({'covered packages' if args.covered else ', '.join(prefixes)})")
    if args.json is not None:
        args.json.write_text(json.dumps(asdict(m), indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
