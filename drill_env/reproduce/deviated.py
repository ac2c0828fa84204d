"""The deviated well: the paper's WOB correction and depth correction on the distributed string (issue 9's figure).

Three runs of the same WOB schedule (40 → 60 → 90 → 60 kN at 120 rpm, 150 s each) and seed:

* ``drill_env/RopControlDeviated-v0`` with the autodriller on the paper's WOB correction (the scenario's default):
  the true downhole WOB, the naive surface WOB a weight indicator shows and the corrected WOB side by side;
* the same with ``wob_correction=False``: the autodriller holds the naive WOB, so the bit gets less by the drag;
* ``drill_env/RopControl-v0`` (the paper's lumped string, vertical): the estimator's ROP and depth error there
  against the distributed string, where eq. 22's lumped ΔL_dyn now meets the string's integrated strain.

Writes ``deviated_wob.png`` and ``summary.json``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.atomicio import savefig, write_text

SCHEDULE_KN = (40.0, 60.0, 90.0, 60.0)  # [kN] WOB setpoints, each held for HOLD_S
HOLD_S = 150
RPM = 120.0
KEYS = ("time_s", "wob_setpoint_kn", "wob_true_kn", "wob_surface_naive_kn", "wob_corrected_kn", "rop_true_m_per_h",
        "rop_est_m_per_h", "rop_measured_m_per_h", "md_error_corrected_m", "md_error_uncorrected_m", "dl_dyn_true_m",
        "dl_dyn_est_m", "stick_slip_index")  # fmt: skip


def run_episode(env_id: str, seed: int, **env_kwargs: Any) -> dict[str, np.ndarray]:
    """The schedule on one env; the info fields of :data:`KEYS` per step."""
    import gymnasium as gym

    import drill_env  # noqa: F401
    from drill_env.envs import setpoints_to_action

    env = gym.make(env_id, **env_kwargs)
    config = env.unwrapped.config  # type: ignore[attr-defined]
    env.reset(seed=seed)
    rows: dict[str, list[float]] = {k: [] for k in KEYS}
    for wob in SCHEDULE_KN:
        a = setpoints_to_action(wob * 1e3, RPM, config)
        for _ in range(HOLD_S):
            _, _, term, trunc, info = env.step(a)
            for k in KEYS:
                rows[k].append(float(info[k]))
            if term or trunc:
                raise RuntimeError(f"{env_id}: the episode ended early at t = {info['time_s']:.0f} s")
    env.close()
    return {k: np.array(v) for k, v in rows.items()}


def _steady(r: dict[str, np.ndarray]) -> np.ndarray:
    """The last 60 s of each hold (the autodriller settled)."""
    t = np.arange(r["time_s"].size)
    return (t % HOLD_S) >= HOLD_S - 60


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def run(out_dir: str | Path, *, seed: int = 0, progress: bool = True) -> dict[str, Any]:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    runs = {}
    jobs = {
        "distributed_corrected": ("drill_env/RopControlDeviated-v0", {}),
        "distributed_naive": ("drill_env/RopControlDeviated-v0", {"wob_correction": False}),
        "lumped": ("drill_env/RopControl-v0", {}),
    }
    it: Any = jobs.items()
    if progress:
        from tqdm.auto import tqdm

        it = tqdm(list(it), desc="deviated", unit="run")
    for name, (env_id, kw) in it:
        runs[name] = run_episode(env_id, seed, **kw)
    c, nv = runs["distributed_corrected"], runs["distributed_naive"]
    ok = _steady(c)
    per_hold = []
    for j, wob in enumerate(SCHEDULE_KN):
        sel = ok & (np.arange(ok.size) // HOLD_S == j)
        per_hold.append({
            "wob_setpoint_kn": wob,
            "wob_true_kn": float(c["wob_true_kn"][sel].mean()),
            "wob_corrected_kn": float(c["wob_corrected_kn"][sel].mean()),
            "wob_surface_naive_kn": float(c["wob_surface_naive_kn"][sel].mean()),
            "stick_slip_index": float(c["stick_slip_index"][sel].mean()),
            "naive_autodriller_wob_true_kn": float(nv["wob_true_kn"][sel].mean()),
        })  # fmt: skip
    for h in per_hold:
        h["corrected_error_pct"] = 100.0 * (h["wob_corrected_kn"] / h["wob_true_kn"] - 1.0)
        h["naive_error_pct"] = 100.0 * (h["wob_surface_naive_kn"] / h["wob_true_kn"] - 1.0)
    est = {}
    for name in ("lumped", "distributed_corrected"):
        r = runs[name]
        late = np.arange(r["time_s"].size) >= 30  # after the filter's start-up
        est[name] = {
            "rop_rmse_m_per_h": _rms(r["rop_est_m_per_h"][late] - r["rop_true_m_per_h"][late]),
            "rop_raw_rmse_m_per_h": _rms(r["rop_measured_m_per_h"][late] - r["rop_true_m_per_h"][late]),
            "md_error_corrected_rms_m": _rms(r["md_error_corrected_m"][late]),
            "md_error_uncorrected_rms_m": _rms(r["md_error_uncorrected_m"][late]),
            "dl_dyn_error_rms_m": _rms(r["dl_dyn_est_m"][late] - r["dl_dyn_true_m"][late]),
            "dl_dyn_true_range_m": float(np.ptp(r["dl_dyn_true_m"][late])),
            "stick_slip_index_mean": float(r["stick_slip_index"][late].mean()),
        }
    summary = {
        "schedule_kn": list(SCHEDULE_KN),
        "hold_s": HOLD_S,
        "rpm": RPM,
        "seed": seed,
        "wob_per_hold": per_hold,
        "estimator": est,
    }
    _figure(out / "deviated_wob.png", runs, summary)
    write_text(out / "summary.json", json.dumps(summary, indent=2))
    return summary


def _figure(path: Path, runs: dict[str, dict[str, np.ndarray]], summary: dict[str, Any]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c, nv, lu = runs["distributed_corrected"], runs["distributed_naive"], runs["lumped"]
    t = c["time_s"]
    fig, ax = plt.subplots(4, 1, figsize=(10, 11), sharex=True)
    a = ax[0]
    a.step(t, c["wob_setpoint_kn"], "k:", where="post", lw=1, label="setpoint")
    a.plot(t, c["wob_true_kn"], color="C0", lw=1.6, label="true downhole WOB")
    a.plot(t, c["wob_corrected_kn"], color="C2", lw=1, label="corrected (paper §2.1, eqs. 3–9)")
    a.plot(t, c["wob_surface_naive_kn"], color="C3", lw=1, label="naive: off-bottom − on-bottom hook load")
    a.set_ylabel("WOB [kN]")
    a.set_title(
        "a) autodriller on the corrected WOB: what each indicator reads (J-well, 4,000 m MD, 60° tangent)"
    )
    a.legend(loc="upper left", fontsize=8, ncol=2)
    a = ax[1]
    a.step(t, nv["wob_setpoint_kn"], "k:", where="post", lw=1, label="setpoint (held on the naive WOB)")
    a.plot(t, nv["wob_true_kn"], color="C3", lw=1.2, label="true WOB, autodriller on the naive WOB")
    a.plot(
        t, c["wob_true_kn"], color="C2", lw=1.2, alpha=0.8, label="true WOB, autodriller on the corrected WOB"
    )
    a.set_ylabel("WOB [kN]")
    a.set_title(
        "b) the naive autodriller puts less weight on the bit: the axial drag of the string sliding down"
    )
    a.legend(loc="upper left", fontsize=8)
    a = ax[2]
    for r, lab, col in (
        (lu, "lumped string (vertical, paper)", "C7"),
        (c, "distributed string (J-well)", "C0"),
    ):
        a.plot(t, r["rop_est_m_per_h"] - r["rop_true_m_per_h"], color=col, lw=0.9, label=lab)
    a.axhline(0.0, color="k", lw=0.5)
    e = summary["estimator"]
    a.set_ylabel("ROP error [m/h]")
    a.set_title(
        f"c) KF's ROP − true ROP: RMSE lumped {e['lumped']['rop_rmse_m_per_h']:.1f} m/h (SSI "
        f"{e['lumped']['stick_slip_index_mean']:.2f}), distributed {e['distributed_corrected']['rop_rmse_m_per_h']:.1f}"
        f" m/h (SSI {e['distributed_corrected']['stick_slip_index_mean']:.2f})"
    )
    a.legend(loc="upper right", fontsize=8)
    a = ax[3]
    a.plot(t, c["dl_dyn_true_m"], color="C0", lw=1.4, label="distributed: true ΔL_dyn (integrated strain)")
    a.plot(t, c["dl_dyn_est_m"], color="C1", lw=1, label="distributed: KF's ΔL_dyn (eq. 22, lumped K_a)")
    a.plot(t, lu["dl_dyn_true_m"], color="C7", lw=1, ls="--", label="lumped: true ΔL_dyn")
    a.set_ylabel("ΔL_dyn [m]")
    a.set_xlabel("time [s]")
    a.set_title(
        f"d) dynamic elongation: the estimator's model error on the distributed string "
        f"(RMS {100 * e['distributed_corrected']['dl_dyn_error_rms_m']:.1f} cm; lumped "
        f"{100 * e['lumped']['dl_dyn_error_rms_m']:.1f} cm)"
    )
    a.legend(loc="lower left", fontsize=8)
    for a in ax:
        a.grid(alpha=0.3)
    fig.tight_layout()
    savefig(fig, path, dpi=110)
    plt.close(fig)
