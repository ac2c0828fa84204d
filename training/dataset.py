"""Offline-RL datasets: episodes of the evaluation harness's agents recorded as Minari datasets.

``drill-env dataset --agents rop_seeker extremum_seeking random --episodes 10 --out DIR`` (also
``python -m training.dataset …``) drives ``gym.make(--env, **--env-kwargs)`` with each agent (a baseline name, an
SB3 model path or ``label=path``: :func:`training.evaluate.parse_agent`) for ``--episodes`` episodes, seeds
``--seed-base … --seed-base + N − 1`` (default 0…: training's seeds, disjoint from the evaluation harness's
100000…), through ``minari.DataCollector(record_infos=True)``, and writes one Minari dataset per agent::

    DIR/drill_env/<Env>/<agent>-v0/          e.g. DIR/drill_env/RopControl/rop_seeker-v0
        data/main_data.hdf5, data/metadata.json

Each episode holds ``observations`` (steps + 1, the reset observation first), ``actions``, ``rewards``,
``terminations``, ``truncations`` and ``infos`` — every ``info`` channel of the env (the physics truth: true and
estimated ROP, bit depth, WOB, torque, bit speed, stick-slip index, wear, the flags …; one entry for the reset and
one per step). The env spec (id and kwargs) is stored, so ``dataset.recover_environment()`` rebuilds the env.
Load with ``MINARI_DATASETS_PATH=DIR`` and ``minari.load_dataset("drill_env/RopControl/rop_seeker-v0")``, or
:func:`open_dataset` with the folder. Needs the ``offline`` extra (minari with h5py and jax).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import re
import shutil
import time
import warnings
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.cliargs import positive_int, seed
from training.cli import add_env_kwargs, parse_env_kwargs

NAMESPACE = "drill_env"
DEFAULT_AGENTS = ("rop_seeker", "extremum_seeking", "random")


@contextlib.contextmanager
def datasets_root(path: str | Path) -> Iterator[Path]:
    """Point ``MINARI_DATASETS_PATH`` at ``path`` for the duration (Minari reads it at every call)."""
    p = Path(path).expanduser().resolve()
    old = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(p)
    try:
        yield p
    finally:
        if old is None:
            os.environ.pop("MINARI_DATASETS_PATH", None)
        else:
            os.environ["MINARI_DATASETS_PATH"] = old


def dataset_id(env_id: str, label: str, version: int = 0) -> str:
    """``drill_env/<Env>/<label>-v<version>``: ``<Env>`` the env id's name without namespace and version."""
    env_name = env_id.split("/")[-1]
    env_name = re.sub(r"-v\d+$", "", env_name)
    name = re.sub(r"[^A-Za-z0-9_]", "_", label)
    return f"{NAMESPACE}/{env_name}/{name}-v{version}"


def open_dataset(where: str | Path) -> Any:
    """A :class:`minari.MinariDataset` from a dataset folder (``…/rop_seeker-v0`` or its ``data/``) or a dataset
    id (looked up under ``MINARI_DATASETS_PATH``)."""
    import minari

    p = Path(where).expanduser()
    if p.is_dir():
        data = p / "data" if (p / "data").is_dir() else p
        if not (data / "metadata.json").is_file():
            raise FileNotFoundError(f"{where}: not a Minari dataset folder (no metadata.json in {data})")
        return minari.MinariDataset(data)
    return minari.load_dataset(str(where))


def record_dataset(
    agent_spec: str,
    episodes: int,
    out: str | Path,
    env_id: str = "drill_env/RopControl-v0",
    env_kwargs: dict[str, Any] | None = None,
    seed_base: int = 0,
    overwrite: bool = False,
    version: int = 0,
) -> Any:
    """Record ``episodes`` episodes of one agent into a Minari dataset under ``out`` (module docstring).

    Returns the :class:`minari.MinariDataset`. An existing dataset of the same id is an error unless
    ``overwrite``.
    """
    import minari

    import drill_env  # noqa: F401  (registers the env ids)
    from drill_env.atomicio import atomic_dir
    from training.evaluate import parse_agent

    if not isinstance(episodes, (int, np.integer)) or episodes < 1:
        raise ValueError(f"episodes must be an integer >= 1, got {episodes!r}")
    spec = parse_agent(agent_spec)
    ds_id = dataset_id(env_id, spec.label, version)
    with datasets_root(out) as root:
        target = root / ds_id
        if target.exists() and not overwrite:
            raise FileExistsError(f"dataset {ds_id} exists in {root} (pass overwrite / --overwrite)")
        target.parent.mkdir(parents=True, exist_ok=True)
        with atomic_dir(target) as staging:  # the dataset appears whole under its id, or not at all
            with datasets_root(staging):
                steps, returns, seconds = _collect(
                    spec, agent_spec, episodes, env_id, env_kwargs, seed_base, ds_id
                )
            for entry in (staging / ds_id).iterdir():  # Minari wrote <staging>/<id>/…: lift it to <staging>/…
                entry.rename(staging / entry.name)
            shutil.rmtree(staging / ds_id.split("/")[0])
        ds = minari.load_dataset(ds_id)
    print(
        f"{ds_id}: {episodes} episodes, {steps} steps, mean return {np.mean(returns):.1f} "
        f"({seconds:.0f} s) -> {target}"
    )
    return ds


def _collect(
    spec: Any, agent_spec: str, episodes: int, env_id: str, env_kwargs: dict[str, Any] | None, seed_base: int,
    ds_id: str,
) -> tuple[int, list[float], float]:  # fmt: skip
    """Run the episodes through Minari's DataCollector and create the dataset (under MINARI_DATASETS_PATH)."""
    import gymnasium as gym
    import minari
    from minari.data_collector.callbacks import StepDataCallback

    class SameInfoKeys(StepDataCallback):
        """Drops ``TimeLimit.truncated``: rl_zoo3, once imported in the process, patches gymnasium's TimeLimit to
        add it on the last step only, and Minari refuses infos whose keys change within an episode."""

        def __call__(self, env: Any, obs: Any, info: dict[str, Any], **kw: Any) -> Any:
            info = {k: v for k, v in info.items() if k != "TimeLimit.truncated"}
            return super().__call__(env, obs, info, **kw)

    env = minari.DataCollector(
        gym.make(env_id, **(env_kwargs or {})), step_data_callback=SameInfoKeys, record_infos=True
    )
    agent = spec.factory(env.unwrapped.config)
    t0 = time.perf_counter()
    steps, returns = 0, []
    for i in range(int(episodes)):
        obs, _ = env.reset(seed=int(seed_base) + i)
        state, start, done, ret = None, True, False, 0.0
        while not done:
            action, state = agent.predict(
                obs, state=state, episode_start=np.array([start]), deterministic=True
            )
            start = False
            obs, reward, term, trunc, _ = env.step(np.asarray(action, dtype=np.float32).reshape(2))
            ret += float(reward)
            steps += 1
            done = bool(term or trunc)
        returns.append(ret)
    seeds = f"{seed_base}…{seed_base + episodes - 1}"
    with warnings.catch_warnings():  # Minari's reminders of optional metadata (permalink, e-mail, eval env)
        warnings.filterwarnings("ignore", message=r"`(code_permalink|author_email|eval_env)` is set to None")
        env.create_dataset(
            dataset_id=ds_id,
            algorithm_name=spec.label,
            author="drill_env",
            description=(
                f"{episodes} episodes of the {spec.label!r} agent ({agent_spec}) on {env_id} "
                f"(kwargs {env_kwargs or {}}), reset seeds {seeds}; infos: every info channel of the env. "
                f"Mean return {np.mean(returns):.1f}. Recorded by drill-env dataset."
            ),
        )
    env.close()
    return steps, returns, time.perf_counter() - t0


def record_datasets(
    agent_specs: Sequence[str],
    episodes: int,
    out: str | Path,
    env_id: str = "drill_env/RopControl-v0",
    **options: Any,
) -> list[Any]:
    """:func:`record_dataset` for every agent (the same seeds for each); ``options``: its ``env_kwargs``,
    ``seed_base`` and ``overwrite`` (a dataset per agent: ``version`` 0)."""
    labels = [dataset_id(env_id, _label(s)) for s in agent_specs]
    dup = sorted({x for x in labels if labels.count(x) > 1})
    if dup:
        raise ValueError(f"--agents: two agents would write the same dataset {dup}; name them label=…")
    return [record_dataset(s, episodes, out, env_id, **options) for s in agent_specs]


def _label(spec: str) -> str:
    if "=" in spec:
        return spec.partition("=")[0]
    p = Path(spec)
    return spec if not p.exists() else (p.parent.name if p.is_file() else p.name)


# ---------------------------------------------------------------------- command line
def add_arguments(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.add_argument(
        "--agents", nargs="+", default=list(DEFAULT_AGENTS), metavar="AGENT",
        help="baseline names, SB3 model paths or label=path (default: rop_seeker extremum_seeking random); "
        "model files are pickles: load only files you trust",
    )  # fmt: skip
    p.add_argument("--episodes", type=positive_int, default=10, help="episodes per agent (default 10)")
    p.add_argument("--out", required=True, help="datasets root (MINARI_DATASETS_PATH for loading them)")
    p.add_argument("--env", default="drill_env/RopControl-v0", help="registered env id")
    p.add_argument("--seed-base", type=seed, default=0, help="reset seed of the first episode (default 0)")
    add_env_kwargs(p, ", stored in the dataset's env spec, e.g. scenario=random max_episode_steps=300")
    p.add_argument("--overwrite", action="store_true", help="replace datasets of the same id")
    return p


def run_from_args(args: argparse.Namespace) -> int:
    from drill_env.cli import make_output_dir

    if args.episodes < 1:
        raise ValueError(f"--episodes must be >= 1, got {args.episodes}")
    out = make_output_dir(args.out)
    specs = [s for item in args.agents for s in item.split(",") if s]
    record_datasets(
        specs, args.episodes, out, args.env, env_kwargs=parse_env_kwargs(args),
        seed_base=args.seed_base, overwrite=args.overwrite,
    )  # fmt: skip
    print(f"written under {out} (load with MINARI_DATASETS_PATH={out})")
    return 0


def _dataset(args: argparse.Namespace) -> int:
    return run_from_args(args)


def add_cli(subparsers: argparse._SubParsersAction) -> None:
    """Add ``dataset`` to the ``drill-env`` parser."""
    d = subparsers.add_parser(
        "dataset",
        help="record agents' episodes as Minari datasets for offline RL",
        description=(__doc__ or "").split("\n\n")[0],
    )
    add_arguments(d)
    d.set_defaults(func=_dataset)


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m training.dataset", description=(__doc__ or "").split("\n\n")[0]
    )
    args = add_arguments(p).parse_args(argv)
    try:
        return run_from_args(args)
    except (ValueError, FileExistsError) as exc:
        p.error(str(exc))  # exits with status 2


if __name__ == "__main__":
    raise SystemExit(main())
