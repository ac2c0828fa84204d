"""The scenarios where estimation is hard: how far the paper's KF and the raw depth difference are from the true ROP
in each (``drill-env reproduce scenarios``; the table of docs/envs.md).

Every scenario is driven at one constant setpoint (94 kN, 152 rpm: inside the map's stable region) for
:data:`N_STEPS` control steps on :data:`SEEDS`; scores are RMSE against the true ROP after the first
:data:`SETTLE_S` s (the filter's start-up), pooled over the seeds:

* ``kf_paper``: ``info["rop_est_m_per_h"]`` of the default estimator (the paper's KF, eqs. 30–47);
* ``raw``: ``info["rop_measured_m_per_h"]``, the measured-depth difference over a control step (what a rig's ROP
  channel shows); on ``heave`` also ``info["rop_raw_m_per_h"]``, the same on the uncompensated block position.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

SCENARIOS = ("default", "rig_1hz", "heave", "hookload_drift", "telemetry", "deviated")
SEEDS = (0, 1, 2, 3)
N_STEPS = 400
SETTLE_S = 30
WOB_N, RPM = 94e3, 152.0


def run_scenario(name: str, seed: int) -> dict[str, np.ndarray]:
    """One episode of ``name`` at the fixed setpoint: true, estimated, measured and raw ROP per step [m/h]."""
    import gymnasium as gym

    import drill_env
    from drill_env.envs import setpoints_to_action

    env_id = "drill_env/RopControlDeviated-v0" if name == "deviated" else drill_env.ENV_IDS[0]
    env = gym.make(env_id) if name == "deviated" else gym.make(env_id, scenario=name)
    a = setpoints_to_action(WOB_N, RPM, env.unwrapped.config)  # type: ignore[attr-defined]
    env.reset(seed=seed)
    keys = ("rop_true_m_per_h", "rop_est_m_per_h", "rop_measured_m_per_h", "rop_raw_m_per_h")
    rows: dict[str, list[float]] = {k: [] for k in keys}
    for _ in range(N_STEPS):
        _, _, term, trunc, info = env.step(a)
        for k in keys:
            rows[k].append(float(info[k]))
        if term or trunc:
            break
    env.close()
    return {k: np.array(v) for k, v in rows.items()}


def _rmse(a: np.ndarray, b: np.ndarray) -> float:
    ok = np.isfinite(a) & np.isfinite(b)
    return float(np.sqrt(np.mean((a[ok] - b[ok]) ** 2))) if ok.any() else math.nan


def run(out_dir: str | Path | None = None, *, progress: bool = True) -> dict[str, Any]:
    """Score every scenario; returns the summary (and writes ``summary.json`` into ``out_dir`` when given)."""
    it: Any = SCENARIOS
    if progress:
        from tqdm.auto import tqdm

        it = tqdm(SCENARIOS, desc="scenarios", unit="scenario")
    per: dict[str, Any] = {}
    for name in it:
        runs = [run_scenario(name, s) for s in SEEDS]
        late = [r[k][SETTLE_S:] for r in runs for k in ("rop_true_m_per_h",)]
        cat = {k: np.concatenate([r[k][SETTLE_S:] for r in runs]) for k in runs[0]}
        per[name] = {
            "kf_paper_rmse_m_per_h": _rmse(cat["rop_est_m_per_h"], cat["rop_true_m_per_h"]),
            "raw_rmse_m_per_h": _rmse(cat["rop_measured_m_per_h"], cat["rop_true_m_per_h"]),
            "raw_uncompensated_rmse_m_per_h": _rmse(cat["rop_raw_m_per_h"], cat["rop_true_m_per_h"]),
            "mean_true_rop_m_per_h": float(np.mean(np.concatenate(late))),
            "n_steps": int(cat["rop_true_m_per_h"].size),
        }
    summary = {
        "setpoint": {"wob_n": WOB_N, "rpm": RPM},
        "seeds": list(SEEDS),
        "settle_s": SETTLE_S,
        "scenarios": per,
    }
    if out_dir is not None:
        from drill_env.atomicio import write_json

        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        write_json(out / "summary.json", summary)
    return summary


STORIES = {
    "default": "the paper's 100 Hz sensors",
    "rig_1hz": "the rig suite logged at 1 Hz, as most rig data is (quantisation, drift, offsets, dropouts)",
    "heave": "a floater heaving ±1.5 m at 12 s; the block sensor moves with the vessel, the compensated string and "
    "the bit do not; the compensation leaves 10 % with a 0.1 rad phase error",
    "hookload_drift": "hook-load calibration drift (0.5 kN/√s) and 3 t of deadline-anchor hysteresis: the autodriller, "
    "acting on the sensed hook load, puts a different WOB on the bit",
    "telemetry": "a downhole sub over mud-pulse telemetry: a frame every 5 s, 10 s late, 5 % lost, outages of ~30 s",
    "deviated": "the distributed string in a 4,000 m J-well (`drill_env/RopControlDeviated-v0`)",
}


def results_parts(summary: dict[str, Any]) -> dict[str, Any]:
    """The published table (:mod:`drill_env.published`)."""
    from drill_env.published import table

    rows = []
    for name, s in summary["scenarios"].items():
        raw = s["raw_rmse_m_per_h"]
        unc = s["raw_uncompensated_rmse_m_per_h"]
        rows.append([f"`{name}`", STORIES[name], s["mean_true_rop_m_per_h"], s["kf_paper_rmse_m_per_h"], raw,
                     unc if name == "heave" else None])  # fmt: skip
    t = table(
        ["scenario", "physical story", "mean true ROP [m/h]", "`kf_paper` RMSE [m/h]", "raw MD difference RMSE [m/h]",
         "on the uncompensated block [m/h]"],
        rows,
        [None, None, ".0f", ".0f", ".0f", ",.0f"],
    )  # fmt: skip
    sp = summary["setpoint"]
    return {
        "values": {"wob_kn": sp["wob_n"] / 1e3, "rpm": sp["rpm"], "n_seeds": len(summary["seeds"]),
                   "n_steps": N_STEPS, "settle_s": summary["settle_s"]},
        "formats": {"wob_kn": ".0f", "rpm": ".0f"},
        "tables": {"rmse": t},
    }  # fmt: skip
