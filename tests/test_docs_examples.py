"""Every ```python block of the docs pages runs as written (blocks fenced ```py are illustrative: they need a
cluster or a trained model, and are not run). A block runs in a fresh namespace in a temporary folder; one that
needs an optional extra is skipped naming it."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tests.conftest import OPTIONAL_MODULES, skip_reason

DOCS = Path(__file__).resolve().parents[1] / "docs"
BLOCKS = [
    (p.name, i, code)
    for p in sorted(DOCS.glob("*.md"))
    for i, code in enumerate(re.findall(r"```python\n(.*?)```", p.read_text(encoding="utf-8"), flags=re.S))
]


def test_docs_have_python_examples():
    assert len(BLOCKS) >= 3


@pytest.mark.parametrize(("page", "index", "code"), BLOCKS, ids=[f"{p}[{i}]" for p, i, _ in BLOCKS])
def test_docs_python_block_runs(page, index, code, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    for mod in OPTIONAL_MODULES:
        if re.search(rf"^\s*(import|from) {mod}\b", code, flags=re.M):
            pytest.importorskip(mod, reason=skip_reason(mod))
    if "drill_env.io" in code:
        pytest.importorskip("pint", reason=skip_reason("pint"))
    ns: dict = {"__name__": "__docs__"}
    exec(compile(code + "\n__block_finished__ = True\n", f"docs/{page}[python block {index}]", "exec"), ns)
    assert ns.get("__block_finished__") is True  # ran to its last line
    names = {k for k in ns if not k.startswith("__")}
    printed = capsys.readouterr().out
    assert names or printed.strip(), (
        f"docs/{page} block {index} neither binds a name nor prints: what does it show?"
    )
