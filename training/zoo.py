"""rl-zoo3-format hyperparameter files, read safely.

``training/hyperparams/<algo>.yml`` maps env ids to the keyword arguments of the SB3 algorithm plus the zoo's own
keys, so the same file works with ``python -m rl_zoo3.train --algo ppo --env drill_env/RopControl-v0
--gym-packages drill_env --conf-file training/hyperparams/ppo.yml``. Read with ``yaml.safe_load`` only; the
zoo's Python-expression strings (``policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh)"``,
``normalize: "{'norm_obs': True, 'norm_reward': False}"``) are parsed by a restricted literal parser
(:func:`parse_expression`), never ``eval``.

Supported zoo keys: ``n_envs``, ``n_timesteps``, ``policy``, ``normalize`` (bool, mapping or string),
``policy_kwargs`` (mapping or string), ``noise_type`` / ``noise_std`` (off-policy action noise), learning-rate and
clip-range schedules ``"lin_<value>"``. Other zoo keys (``env_wrapper``, ``frame_stack``, ``callback`` …) raise
ValueError. Everything else is passed to the algorithm's constructor.

**rl_zoo3 on the native batch env.** rl_zoo3 builds its envs with SB3's ``make_vec_env`` and a ``DummyVecEnv``
(``--vec-env dummy|subproc``): n single envs stepped one by one in Python, about half the speed of the project
trainer. :func:`native_vec_env` is a drop-in ``vec_env_cls`` for it: given the zoo's env factories it builds one
:class:`~training.vec_env.DrillingSB3VecEnv` of the same size and config (``--env-kwargs`` included, read from the
first factory's env), keeps the zoo's Monitor file (``<log folder>/<algo>/<env>_<n>/0.monitor.csv``, written by a
``VecMonitor``) and its seeding (``seed + i``), and falls back to ``DummyVecEnv`` — saying why — for other env ids,
for an ``env_wrapper`` or a ``TimeLimit`` shorter than the scenario. ``python -m training.zoo <rl_zoo3.train
arguments>`` is ``python -m rl_zoo3.train`` with it installed (:func:`use_native_vec_env` sets rl_zoo3's
``ExperimentManager.default_vec_env_cls``, the zoo's own hook for special VecEnvs). The zoo writes under
``-f/--log-folder`` (default ``logs/``, relative to the working directory; ``logs/`` is git-ignored).
"""

from __future__ import annotations

import ast
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import yaml

from drill_env.cliargs import missing_extra_message

HYPERPARAMS_DIR = Path(__file__).resolve().parent / "hyperparams"
ZOO_KEYS = ("n_envs", "n_timesteps", "policy", "normalize", "noise_type", "noise_std")
UNSUPPORTED_ZOO_KEYS = ("env_wrapper", "frame_stack", "callback", "vec_env_wrapper", "normalize_kwargs")

# names allowed inside policy_kwargs strings: torch activation functions and optimisers
_ACTIVATIONS = ("ReLU", "Tanh", "ELU", "LeakyReLU", "SiLU", "GELU", "Sigmoid", "Softplus")
_OPTIMIZERS = ("Adam", "AdamW", "RMSprop", "SGD")


def _allowed_names() -> dict[str, Any]:
    import torch

    names: dict[str, Any] = {"True": True, "False": False, "None": None}
    for a in _ACTIVATIONS:
        cls = getattr(torch.nn, a)
        for prefix in ("nn.", "th.nn.", "torch.nn."):
            names[prefix + a] = cls
    for o in _OPTIMIZERS:
        cls = getattr(torch.optim, o)
        for prefix in ("optim.", "th.optim.", "torch.optim."):
            names[prefix + o] = cls
    return names


def _dotted(node: ast.AST) -> str | None:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        base = _dotted(node.value)
        return None if base is None else f"{base}.{node.attr}"
    return None


def parse_expression(text: str) -> Any:
    """A zoo-style Python literal: numbers, strings, lists, tuples, dicts, ``dict(key=value, …)`` calls and the
    whitelisted names (``nn.ReLU``, ``nn.Tanh``, ``th.optim.Adam`` …, True / False / None). Anything else — other
    calls, attribute access, operators except unary minus — raises ValueError."""
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise ValueError(f"cannot parse hyperparameter expression {text!r}: {exc.msg}") from None
    names = _allowed_names()

    def ev(node: ast.AST) -> Any:
        if isinstance(node, ast.Constant):
            return node.value
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            v = ev(node.operand)
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                return -v
        if isinstance(node, ast.List):
            return [ev(e) for e in node.elts]
        if isinstance(node, ast.Tuple):
            return tuple(ev(e) for e in node.elts)
        if isinstance(node, ast.Dict):
            if any(k is None for k in node.keys):
                raise ValueError(f"'**' is not allowed in {text!r}")
            return {ev(k): ev(v) for k, v in zip(node.keys, node.values)}  # type: ignore[arg-type]
        if isinstance(node, ast.Call) and _dotted(node.func) == "dict" and not node.args:
            if any(kw.arg is None for kw in node.keywords):
                raise ValueError(f"'**' is not allowed in {text!r}")
            return {kw.arg: ev(kw.value) for kw in node.keywords}
        name = _dotted(node)
        if name is not None and name in names:
            return names[name]
        raise ValueError(
            f"hyperparameter expression {text!r}: {ast.dump(node)[:60]} is not allowed "
            f"(literals, dict(...), and {sorted(n for n in names if n.startswith('nn.'))} only)"
        )

    return ev(tree.body)


def linear_schedule(initial: float) -> Callable[[float], float]:
    """The zoo's ``lin_<value>``: value × progress_remaining."""

    def schedule(progress_remaining: float) -> float:
        return progress_remaining * initial

    schedule.__name__ = f"lin_{initial:g}"
    return schedule


def hyperparams_file(algo: str, directory: str | Path | None = None) -> Path:
    d = Path(directory) if directory is not None else HYPERPARAMS_DIR
    p = d if d.is_file() else d / f"{algo.lower()}.yml"
    if not p.is_file():
        raise FileNotFoundError(f"no hyperparameter file {p}")
    return p


def load_hyperparams(algo: str, env_id: str, path: str | Path | None = None) -> dict[str, Any]:
    """The raw (zoo-format) hyperparameters of ``env_id`` in ``<algo>.yml`` (``path``: a file or a folder)."""
    p = hyperparams_file(algo, path)
    data = yaml.safe_load(p.read_text())
    if not isinstance(data, dict):
        raise ValueError(f"{p}: expected a mapping of env ids to hyperparameters")
    if env_id not in data:
        raise ValueError(f"{p}: no hyperparameters for {env_id!r} (has {sorted(data)})")
    hp = data[env_id]
    if not isinstance(hp, dict):
        raise ValueError(f"{p}: {env_id!r} must map to a mapping")
    return dict(hp)


def _schedule(value: Any) -> Any:
    if isinstance(value, str) and value.startswith("lin_"):
        return linear_schedule(float(value[4:]))
    if isinstance(value, str):
        try:
            return float(value)  # PyYAML reads "3e-4" (no dot) as a string
        except ValueError:
            return value
    return value


def resolve(hp: dict[str, Any], n_actions: int = 2) -> dict[str, Any]:
    """Split zoo keys from algorithm kwargs and parse the strings. Returns a dict with ``n_envs``,
    ``n_timesteps``, ``policy``, ``normalize`` (a dict of VecNormalize kwargs or None) and ``algo_kwargs``
    (``policy_kwargs`` parsed, schedules built, ``action_noise`` made from ``noise_type`` / ``noise_std``)."""
    hp = dict(hp)
    bad = sorted(set(hp) & set(UNSUPPORTED_ZOO_KEYS))
    if bad:
        raise ValueError(f"unsupported zoo hyperparameter(s) {bad} (supported zoo keys: {list(ZOO_KEYS)})")
    out: dict[str, Any] = {
        "n_envs": int(hp.pop("n_envs", 1)),
        "n_timesteps": int(float(hp.pop("n_timesteps", 1e6))),
        "policy": str(hp.pop("policy", "MlpPolicy")),
    }
    norm = hp.pop("normalize", False)
    if isinstance(norm, str):
        norm = parse_expression(norm) if norm.strip().startswith(("{", "dict")) else norm.lower() == "true"
    if norm is True:
        norm = {}
    if norm not in (False, None) and not isinstance(norm, dict):
        raise ValueError(f"normalize must be a bool, a mapping or a mapping string, got {norm!r}")
    out["normalize"] = dict(norm) if isinstance(norm, dict) else None
    kw: dict[str, Any] = {}
    noise_type, noise_std = hp.pop("noise_type", None), hp.pop("noise_std", None)
    for k, v in hp.items():
        if k == "policy_kwargs":
            v = parse_expression(v) if isinstance(v, str) else dict(v)
        elif k in ("learning_rate", "clip_range", "clip_range_vf"):
            v = _schedule(v)
        elif k == "train_freq" and isinstance(v, list):
            v = tuple(v)
        elif isinstance(v, str):
            v = _schedule(v)
        kw[k] = v
    if noise_type is not None:
        import numpy as np
        from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

        std = float(noise_std if noise_std is not None else 0.1) * np.ones(n_actions)
        if "normal" in noise_type:
            kw["action_noise"] = NormalActionNoise(mean=np.zeros(n_actions), sigma=std)
        elif "ornstein-uhlenbeck" in noise_type:
            kw["action_noise"] = OrnsteinUhlenbeckActionNoise(mean=np.zeros(n_actions), sigma=std)
        else:
            raise ValueError(f"noise_type must be 'normal' or 'ornstein-uhlenbeck', got {noise_type!r}")
    out["algo_kwargs"] = kw
    return out


def describe(resolved: dict[str, Any]) -> dict[str, Any]:
    """A YAML-safe view of resolved hyperparameters (classes and schedules by name) for the run folder."""

    def plain(v: Any) -> Any:
        if isinstance(v, dict):
            return {str(k): plain(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [plain(x) for x in v]
        if isinstance(v, bool) or v is None:
            return v
        for t in (int, float, str):  # also numpy scalars and str subclasses (torch's version string)
            if isinstance(v, t):
                return t(v)
        if isinstance(v, type):
            return f"{v.__module__}.{v.__qualname__}"
        return getattr(v, "__name__", None) or repr(v)

    return plain(resolved)


# ----------------------------------------------------------------------------- rl_zoo3 hook
_PLAIN_WRAPPERS = ("Monitor", "OrderEnforcing", "PassiveEnvChecker", "TimeLimit")


def _native_reason(env: Any) -> str | None:
    """Why ``env`` (a zoo factory's product) cannot be replaced by the native batch env; None if it can."""
    import gymnasium as gym

    from drill_env.envs.config import get_scenario
    from drill_env.envs.drilling import DrillingEnv

    if not isinstance(env.unwrapped, DrillingEnv):
        return f"{type(env.unwrapped).__name__} is not a drilling env"
    e = env
    while e is not env.unwrapped:
        name = type(e).__name__
        # any TimeLimit, also rl_zoo3's PatchedTimeLimit (gym.make adds one: the ids carry max_episode_steps)
        time_limit = isinstance(e, gym.wrappers.TimeLimit)
        if name not in _PLAIN_WRAPPERS and not time_limit:
            return f"wrapper {name} (an env_wrapper) cannot be applied inside the batch"
        if time_limit:
            cfg = env.unwrapped.config
            steps = int(round(get_scenario(cfg.scenario).duration_s / cfg.control_period_s))
            if e._max_episode_steps < steps:
                return f"TimeLimit of {e._max_episode_steps} steps is shorter than the scenario ({steps})"
        e = e.env
    return None


def native_vec_env(env_fns: Sequence[Callable[[], Any]], **vec_env_kwargs: Any) -> Any:
    """A ``vec_env_cls`` for SB3's / rl_zoo3's ``make_vec_env``: one :class:`DrillingSB3VecEnv` of
    ``len(env_fns)`` rigs (module docstring). Builds the first factory's env once to read its config, wrappers and
    Monitor file; ``vec_env_kwargs`` (DummyVecEnv takes none) must be empty."""
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor

    from training.vec_env import DrillingSB3VecEnv

    if vec_env_kwargs:
        raise ValueError(f"native_vec_env takes no vec_env_kwargs, got {sorted(vec_env_kwargs)}")
    if not env_fns:
        raise ValueError("native_vec_env needs at least one env factory")
    probe = env_fns[0]()
    reason = _native_reason(probe)
    if reason is not None:
        probe.close()
        print(f"native_vec_env: DummyVecEnv instead of the native batch env: {reason}", file=sys.stderr)
        return DummyVecEnv(list(env_fns))
    config = probe.unwrapped.config
    monitor_file: str | None = None
    info_keywords: tuple[str, ...] = ()
    e = probe
    while e is not probe.unwrapped:
        if isinstance(e, Monitor):
            info_keywords = e.info_keywords
            if e.results_writer is not None:
                monitor_file = e.results_writer.file_handler.name
        e = e.env
    probe.close()  # closes the Monitor file; the VecMonitor below rewrites it
    venv = DrillingSB3VecEnv(len(env_fns), config)  # seeded by make_vec_env's vec_env.seed(seed) (seed + i)
    return VecMonitor(venv, filename=monitor_file, info_keywords=info_keywords)


def use_native_vec_env() -> None:
    """Make rl_zoo3's ``ExperimentManager`` build its envs with :func:`native_vec_env`."""
    from rl_zoo3.exp_manager import ExperimentManager

    # a staticmethod: the manager reads it through self, and a plain function would become a bound method
    ExperimentManager.default_vec_env_cls = staticmethod(native_vec_env)  # type: ignore[assignment]


def main(argv: Sequence[str] | None = None) -> None:
    """``python -m training.zoo <rl_zoo3.train arguments>``: the zoo's train script on the native batch env;
    ``--gym-packages drill_env`` and ``--num-threads 1`` (torch threads, the project trainer's default) are added
    when missing."""
    try:
        from rl_zoo3.train import train
    except ImportError:
        raise SystemExit(f"python -m training.zoo {missing_extra_message('rl_zoo3')}") from None
    args = list(sys.argv[1:] if argv is None else argv)
    if "--gym-packages" not in args:
        args += ["--gym-packages", "drill_env"]
    if (
        "--num-threads" not in args
    ):  # as the project trainer's --threads 1: more torch threads contend on few cores
        args += ["--num-threads", "1"]
    use_native_vec_env()
    old, sys.argv = sys.argv, ["rl_zoo3.train", *args]
    try:
        train()
    finally:
        sys.argv = old


if __name__ == "__main__":
    main()
