"""Golden outputs: a refactor changes no result.

The files under ``tests/data/golden/`` were recorded from the code *before* the architecture change (issue 8:
named state, one equation once) with ``python tests/test_golden.py --record``; this test recomputes every case and
compares it with the recording to 1e-12 relative (NaN where NaN). Record again only for a change that is meant to
change results, and say so in the commit.

Cases: observations, rewards and ``info`` of the three registered envs for two seeds × 300 steps (plus the downhole
sub and the ``measured`` / ``true`` observation modes; the distributed string of ``RopControlDeviated-v0`` × 150),
a stick-slip run of ``simulate_lumped``, the summaries of ``reproduce case1`` and ``case2``, one replay of the shared
Volve log, and the observer benchmark's ``--quick`` table. Pinned before issue 22 (a refactor of the step's tables,
records and kernels): the estimation scenarios ``rig_1hz``, ``heave``, ``hookload_drift`` and ``telemetry``, the
observers ``ukf`` and ``alpha_beta`` in the loop, ``reward_mode="cost_per_metre"`` over a short episode, and the
native vector env (3 envs) on 1 and 2 numba threads.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest

GOLDEN = Path(__file__).parent / "data" / "golden"
SHARED = Path(os.environ.get("DRILL_ENV_DATA") or Path(__file__).resolve().parents[2] / "shared" / "data")
VOLVE_CSV = SHARED / "volve_f9a" / "F-9A_time_30s.csv"
RTOL = 1e-12
ATOL = 1e-300
# The observer benchmark's filters multiply small matrices through numpy's BLAS, whose kernel OpenBLAS picks by CPU
# (AVX2 vs AVX-512, ...): results differ in the last bits between machines (measured: 44 of 169 rows differ at
# ~1e-12 between OpenBLAS's Haswell and Sandybridge kernels on one machine). The particle filter's resampling turns
# those bits into different particle sets (heavy_noise: RMSE 22.77 vs 22.26 m/h, NEES 9.0e5 vs 7.8e5 recorded on
# another machine), so its rows are compared loosely; every other row to 1e-9. Same machine and kernel: bit-equal.
BLAS_RTOL = 1e-9
PF_RTOL = 0.25
N_STEPS = 300
# Recorded before the architecture change, when the rig acted on the true hook load and top-drive speed: these
# cases pin that behaviour through ``rig_feedback="true"``.
_TRUE_FEEDBACK = {"rig_feedback": "true"}
_CONN = {"n_steps": 700, "action_center": (0.5, 0.5), "action_spread": 0.3}  # 1st connection: 510 s
ENV_CASES: dict[str, tuple[str, dict[str, Any]]] = {
    "default": ("drill_env/RopControl-v0", {**_TRUE_FEEDBACK}),
    "random": ("drill_env/RopControlRandom-v0", {**_TRUE_FEEDBACK}),
    "connections": ("drill_env/RopControlConnections-v0", {**_CONN, **_TRUE_FEEDBACK}),
    "downhole": ("drill_env/RopControl-v0", {"downhole": True, **_TRUE_FEEDBACK}),
    "measured": ("drill_env/RopControl-v0", {"observation": "measured", **_TRUE_FEEDBACK}),
    "true": ("drill_env/RopControl-v0", {"observation": "true", **_TRUE_FEEDBACK}),
    # recorded when the rig started to act on what it senses (issue 10): the default since then
    "sensed_default": ("drill_env/RopControl-v0", {}),
    "sensed_random": ("drill_env/RopControlRandom-v0", {}),
    "sensed_connections": ("drill_env/RopControlConnections-v0", {**_CONN}),
    # recorded before the distributed loop shared the lumped loop's rig control and statistics (a refactor)
    "deviated": ("drill_env/RopControlDeviated-v0", {"n_steps": 150}),
    # recorded before issue 22 (tables, records, kernel factories): the estimation scenarios (the general sensor
    # path, heave compensation, drift + hysteresis, the telemetered downhole rows), observers of the registry in
    # the loop (ObserverBank: measure_step / finish_step apart) and the cost-per-metre terminal reward
    "rig_1hz": ("drill_env/RopControl-v0", {"scenario": "rig_1hz", "n_steps": 150}),
    "heave": ("drill_env/RopControl-v0", {"scenario": "heave", "n_steps": 150}),
    "hookload_drift": ("drill_env/RopControl-v0", {"scenario": "hookload_drift", "n_steps": 150}),
    "telemetry": ("drill_env/RopControl-v0", {"scenario": "telemetry", "n_steps": 150}),
    "ukf": ("drill_env/RopControl-v0", {"estimator": "ukf", "n_steps": 60}),
    "alpha_beta": ("drill_env/RopControl-v0", {"estimator": "alpha_beta", "n_steps": 100}),
    "cost_per_metre": (
        "drill_env/RopControl-v0",
        {"reward_mode": "cost_per_metre", "short": 150.0, "n_steps": 200},
    ),
}
# the native vector env (3 envs, with autoreset) on 1 and 2 numba threads: the serial and parallel kernels (control
# step fast / general sensing, post step, the distributed loop); recorded before issue 22
VECTOR_CASES: dict[str, tuple[str, dict[str, Any]]] = {
    "default": ("drill_env/RopControl-v0", {"n_steps": 120, "short": 60.0}),
    "rig_1hz": ("drill_env/RopControl-v0", {"scenario": "rig_1hz", "n_steps": 80}),
    "deviated": ("drill_env/RopControlDeviated-v0", {"n_steps": 40}),
    "alpha_beta": ("drill_env/RopControl-v0", {"estimator": "alpha_beta", "n_steps": 40}),
}
VECTOR_ENVS = 3
PATH_KEYS = ("summary/source",)  # file paths in the recordings (compared by file name)
# timings and paths are not results
VOLATILE = ("compute_s", "runtime_s", "read_s", "elapsed_s", "files", "cost_us_per_step", "_s_wall")


def _env_kwargs(extra: dict[str, Any]) -> dict[str, Any]:
    kw = dict(extra)
    for k in ("n_steps", "action_center", "action_spread"):
        kw.pop(k, None)
    short = kw.pop("short", None)
    if short is not None:  # a short episode (the default formation): truncation within the recorded steps
        from drill_env.envs import Scenario

        kw["scenario"] = Scenario(name="short", duration_s=float(short))
    if kw.pop("downhole", False):
        from drill_env.sensing import SensorConfig

        kw["sensors"] = SensorConfig.paper(include_downhole=True)
    return kw


def env_case(name: str, seed: int) -> dict[str, np.ndarray]:
    """Run ``N_STEPS`` seeded random actions (the episode may end earlier) and stack everything."""
    import gymnasium as gym

    import drill_env  # noqa: F401

    env_id, extra = ENV_CASES[name]
    env = gym.make(env_id, **_env_kwargs(extra)).unwrapped
    rng = np.random.default_rng(1000 + seed)
    obs, info0 = env.reset(seed=seed)
    out: dict[str, list] = {"obs": [obs], "reward": [], "terminated": [], "truncated": []}
    for k, v in info0.items():
        if isinstance(v, (int, float, bool, np.number)):
            out.setdefault(f"reset_info/{k}", []).append(float(v))
    for _ in range(int(extra.get("n_steps", N_STEPS))):
        c, w = np.asarray(extra.get("action_center", (0.0, 0.0))), float(extra.get("action_spread", 1.0))
        a = (c + w * rng.uniform(-1.0, 1.0, size=2)).astype(np.float32)
        obs, r, term, trunc, info = env.step(a)
        out["obs"].append(obs)
        out["reward"].append(r)
        out["terminated"].append(float(term))
        out["truncated"].append(float(trunc))
        for k, v in info.items():
            if isinstance(v, (int, float, bool, np.number)):
                out.setdefault(f"info/{k}", []).append(float(v))
        if term or trunc:
            break
    env.close()
    return {k: np.asarray(v, dtype=np.float64) for k, v in out.items()}


def vector_case(name: str, threads: int) -> dict[str, np.ndarray]:
    """``VECTOR_ENVS`` envs of the native vector env on ``threads`` numba threads, seeded random actions."""
    from drill_env.envs import DrillingVectorEnv

    env_id, extra = VECTOR_CASES[name]
    kw = _env_kwargs(extra)
    if env_id.endswith("Deviated-v0"):
        kw.setdefault("scenario", "deviated")
    env = DrillingVectorEnv(VECTOR_ENVS, num_threads=threads, **kw)
    rng = np.random.default_rng(2000 + threads)
    obs, info0 = env.reset(seed=7)
    out: dict[str, list] = {"obs": [obs], "reward": [], "terminated": [], "truncated": []}
    for k, v in info0.items():
        if not k.startswith("_") and np.asarray(v).dtype.kind in "biuf":
            out.setdefault(f"reset_info/{k}", []).append(np.asarray(v, dtype=np.float64))
    for _ in range(int(extra["n_steps"])):
        a = rng.uniform(-1.0, 1.0, size=(VECTOR_ENVS, 2)).astype(np.float32)
        obs, r, term, trunc, info = env.step(a)
        out["obs"].append(obs)
        out["reward"].append(r)
        out["terminated"].append(term.astype(np.float64))
        out["truncated"].append(trunc.astype(np.float64))
        for k, v in info.items():
            if not k.startswith("_") and np.asarray(v).dtype.kind in "biuf":
                out.setdefault(f"info/{k}", []).append(np.asarray(v, dtype=np.float64))
    env.close()
    return {k: np.asarray(v, dtype=np.float64) for k, v in out.items()}


def lumped_case() -> dict[str, np.ndarray]:
    from drill_env.physics import simulate_lumped

    r = simulate_lumped(
        duration_s=8.0, dt_s=1e-3, top_speed_m_per_s=0.01, rotary_speed_rad_per_s=10.0, rock_energy_pa=110e6,
        axial_kick_m=1e-5, record_every=7,
    )  # fmt: skip
    return {
        f: np.asarray(getattr(r, f), dtype=np.float64) for f in ("t", "x", "v", "phi", "omega", "wob", "tob")
    }


def _flatten(prefix: str, obj: Any, out: dict[str, Any]) -> None:
    if any(v in prefix for v in VOLATILE):
        return
    if isinstance(obj, dict):
        for k, v in obj.items():
            _flatten(f"{prefix}/{k}" if prefix else str(k), v, out)
    elif isinstance(obj, (list, tuple)):
        if all(isinstance(v, (int, float, bool)) or v is None for v in obj):
            out[prefix] = np.array([np.nan if v is None else float(v) for v in obj], dtype=np.float64)
        else:
            for j, v in enumerate(obj):
                _flatten(f"{prefix}/{j}", v, out)
    elif isinstance(obj, bool) or isinstance(obj, (int, float)):
        out[prefix] = np.array([float(obj)])
    elif isinstance(obj, str):
        out[prefix] = obj
    elif obj is None:
        out[prefix] = np.array([np.nan])


def summary_case(case: str) -> dict[str, Any]:
    from drill_env.reproduce import case1, case2

    with tempfile.TemporaryDirectory() as d:
        s = (
            case1.run(Path(d), progress=False)
            if case == "case1"
            else case2.run(Path(d), seed=0, progress=False)
        )
    out: dict[str, Any] = {}
    _flatten("", json.loads(json.dumps(s, default=float)), out)
    return out


def _read_csv(path: Path) -> dict[str, Any]:
    with path.open(newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    head, body = rows[0], rows[1:]
    out: dict[str, Any] = {}
    for j, name in enumerate(head):
        col = [r[j] if j < len(r) else "" for r in body]
        try:
            out[name] = np.array([float(c) if c != "" else np.nan for c in col], dtype=np.float64)
        except ValueError:
            out[name] = "\n".join(col)
    return out


def replay_case() -> dict[str, Any]:
    from drill_env.replay import replay

    with tempfile.TemporaryDirectory() as d:
        res = replay(VOLVE_CSV, "volve_f9a_time_30s", Path(d) / "out", figure=False)
        out = {f"replay/{k}": v for k, v in _read_csv(res.files["replay_csv"]).items()}
        out.update({f"segments/{k}": v for k, v in _read_csv(res.files["segments_csv"]).items()})
        summary = json.loads(Path(res.files["summary_json"]).read_text(encoding="utf-8"))
    _flatten("summary", summary, out)
    return out


def observer_bench_case() -> dict[str, Any]:
    from drill_env.observer_bench.bench import benchmark_observers

    with tempfile.TemporaryDirectory() as d:
        benchmark_observers(Path(d), quick=True, workers=1, figures=False, progress=False)
        table = _read_csv(Path(d) / "leaderboard.csv")
    return {k: v for k, v in table.items() if not any(x in k for x in VOLATILE)}


CASES: dict[str, Any] = {
    **{f"env_{n}_seed{s}": (lambda n=n, s=s: env_case(n, s)) for n in ENV_CASES for s in (0, 1)},
    **{f"vector_{n}_threads{t}": (lambda n=n, t=t: vector_case(n, t)) for n in VECTOR_CASES for t in (1, 2)},
    "lumped_stick_slip": lumped_case,
    "reproduce_case1": lambda: summary_case("case1"),
    "reproduce_case2": lambda: summary_case("case2"),
    "replay_volve_f9a": replay_case,
    "observer_bench_quick": observer_bench_case,
}


def _save(name: str, data: dict[str, Any]) -> None:
    GOLDEN.mkdir(parents=True, exist_ok=True)
    arrays = {k: v for k, v in data.items() if isinstance(v, np.ndarray)}
    texts = {k: v for k, v in data.items() if isinstance(v, str)}
    np.savez_compressed(GOLDEN / f"{name}.npz", **arrays)
    (GOLDEN / f"{name}.json").write_text(json.dumps({"texts": texts, "keys": sorted(data)}, indent=1) + "\n")


def _load(name: str) -> dict[str, Any]:
    with np.load(GOLDEN / f"{name}.npz") as z:
        data: dict[str, Any] = {k: z[k] for k in z.files}
    meta = json.loads((GOLDEN / f"{name}.json").read_text())
    data.update(meta["texts"])
    return data


def compare(
    name: str, got: dict[str, Any], want: dict[str, Any], rtol: float | np.ndarray = RTOL
) -> list[str]:
    """Differences between a recomputed case and its recording (empty if equal to ``rtol``, a scalar or one per
    row, NaN where NaN)."""
    errs = []
    missing = sorted(set(want) - set(got))
    if missing:
        errs.append(f"{name}: keys missing now: {missing[:8]}")
    for k in sorted(set(want) & set(got)):
        w, g = want[k], got[k]
        if isinstance(w, str) or isinstance(g, str):
            if k in PATH_KEYS:  # where the data lies is not a result: compare the file name only
                w, g = Path(str(w)).name, Path(str(g)).name
            if w != g:
                errs.append(f"{name}/{k}: text differs")
            continue
        g = np.asarray(g, dtype=np.float64)
        if g.shape != w.shape:
            errs.append(f"{name}/{k}: shape {g.shape} != {w.shape}")
            continue
        nan_w, nan_g = np.isnan(w), np.isnan(g)
        if not np.array_equal(nan_w, nan_g):
            errs.append(f"{name}/{k}: NaN pattern differs at {np.flatnonzero(nan_w != nan_g)[:5]}")
            continue
        ok = ~nan_w
        tol = np.broadcast_to(np.asarray(rtol, dtype=np.float64), w.shape)[ok] if np.ndim(rtol) else rtol
        if not np.all(np.abs(g[ok] - w[ok]) <= ATOL + tol * np.abs(w[ok])):
            d = np.abs(g[ok] - w[ok]) / np.maximum(np.abs(w[ok]), 1e-300)
            j = int(np.argmax(d))
            errs.append(f"{name}/{k}: max rel diff {d[j]:.3g} at {j} ({g[ok][j]!r} vs {w[ok][j]!r})")
    return errs


def _rtol(name: str, want: dict[str, Any]) -> float | np.ndarray:
    """The tolerance of a case: RTOL, except the observer benchmark (BLAS-dependent; see BLAS_RTOL)."""
    if name != "observer_bench_quick":
        return RTOL
    observers = str(want["observer"]).split("\n")
    return np.where(np.array(observers) == "pf", PF_RTOL, BLAS_RTOL)


def _needs_shared(name: str) -> bool:
    return name == "replay_volve_f9a"


@pytest.mark.parametrize("name", sorted(CASES))
def test_golden(name: str) -> None:
    if not (GOLDEN / f"{name}.npz").exists():
        pytest.fail(f"golden recording {name} missing: run `python tests/test_golden.py --record`")
    if _needs_shared(name) and not VOLVE_CSV.exists():
        pytest.skip(f"shared real-log data not found at {VOLVE_CSV}")
    if name == "replay_volve_f9a":
        pytest.importorskip("pint", reason="the log readers need pint (extra `logs`)")
    got = CASES[name]()
    want = _load(name)
    errs = compare(name, got, want, _rtol(name, want))
    assert not errs, "\n".join(errs[:20])


def test_golden_compare_detects_a_change() -> None:
    """The comparison itself can fail: a 1e-10 relative change in one value is reported."""
    want = {"a": np.array([1.0, np.nan, 3.0]), "t": "x"}
    assert compare("c", dict(want), want) == []
    assert compare("c", {"a": np.array([1.0, np.nan, 3.0 * (1 + 1e-10)]), "t": "x"}, want)
    assert compare("c", {"a": np.array([1.0, 2.0, 3.0]), "t": "x"}, want)
    assert compare("c", {"a": np.array([1.0, np.nan, 3.0]), "t": "y"}, want)
    assert math.isclose(RTOL, 1e-12)
    # per-row tolerances: a loose row does not hide a change in a strict one
    rows = np.array([0.15, 1e-9, 1e-9])
    assert compare("c", {"a": np.array([1.1, np.nan, 3.0]), "t": "x"}, want, rows) == []
    assert compare("c", {"a": np.array([1.0, np.nan, 3.0 * (1 + 1e-8)]), "t": "x"}, want, rows)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="record or check the golden outputs")
    ap.add_argument("--record", action="store_true", help="write tests/data/golden/ from the current code")
    ap.add_argument("--only", nargs="*", default=None, help="case names")
    args = ap.parse_args(argv)
    bad = 0
    for name in args.only or sorted(CASES):
        data = CASES[name]()
        if args.record:
            _save(name, data)
            print(f"recorded {name}: {len(data)} keys")
        else:
            errs = compare(name, data, _load(name))
            bad += bool(errs)
            print(f"{name}: {'OK' if not errs else chr(10).join(errs[:10])}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
