"""Case 2 of the paper (§5.2, Figures 3–5): Kalman ROP estimation over 5500 s at 0.01 s.

Simulated truth: the Table 2 lumped string (M = 3.4e4 kg) integrated at 1e-3 s (converged) and sampled at the
paper's 0.01 s, driven through a well programme with on-bottom drilling at several block speeds, a time-varying ε
sweeping the paper's 0–110 MPa range, an off-bottom pick-up, a 60 m wiper trip (tripping out and in with the top
drive stopped) and a connection-like pick-up. Depth bookkeeping (docs/physics.md decisions, paper eqs. 23–24, 34–35):

* true bit depth z = z_0 + X(t) − X(0); measured depth MD_measured = tally + block travel;
* ΔL_static from Table 1 (:func:`drill_env.physics.static_elongation`) at the reference WOB, constant over the run
  (the paper neglects d/dt ΔL_static, §3);
* ΔL_dyn (truth) is the lumped spring-deflection fluctuation (X − U_top) − (W_s − W_ref)/K_a, i.e. eq. (22) with the
  string's own compliance 1/K_a;
* sensors: y1 = MD̃ = MD_measured − MD_initial + ΔL_static (eq. 35) and y2 = ΔL_dyn, with white noise of the
  paper's R (σ = 1 cm and 3.16 cm), drawn from a seeded generator;
* the KF is the paper's (Q, R of §5.2, dt = 0.01 s).

"True ROP" is the bit's axial velocity averaged over a centred 1 s window (instantaneous bit velocity in stick-slip
swings by orders of magnitude within a second). The summary reports the RMSE against it of raw differentiation of
measured depth (at the 0.01 s sample step, as the paper's "raw ROP", and over 1 s as a fairer baseline) and of
the KF estimate, plus the MD error with and without the correction.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.atomicio import savefig, write_text
from drill_env.estimation import RopKalmanFilter
from drill_env.params import paper_table2
from drill_env.physics.depth import dynamic_elongation_lumped
from drill_env.physics.formation import paper_time_varying_rock_energy
from drill_env.physics.lumped import SCHEDULE_DTYPE, LumpedState, pack_params, run_schedule, set_steady_state
from drill_env.physics.static_elongation import static_elongation

DURATION_S = 5500.0
SAMPLE_S = 0.01  # [s] the paper's KF step
DT_PHYS_S = 1e-3  # [s] converged physics step
MD_INITIAL_M = 5000.0  # [m] bit depth at t = 0 (the Table 1 string length)
M_PER_H = 3600.0

# (start time [s], block speed [m/s], top-drive speed [rad/s], phase label)
PROGRAMME: tuple[tuple[float, float, float, str], ...] = (
    (0.0, 25 / M_PER_H, 12.0, "drilling"),
    (1500.0, -0.05, 12.0, "pick-up"),
    (1560.0, -0.25, 0.0, "trip out"),
    (1800.0, 0.25, 0.0, "trip in"),
    (2040.0, 0.05, 12.0, "slack off to bottom"),
    (2100.0, 35 / M_PER_H, 12.0, "drilling"),
    (3600.0, -0.05, 12.0, "pick-up (connection)"),
    (3650.0, 0.05, 12.0, "slack off to bottom"),
    (3700.0, 20 / M_PER_H, 10.0, "drilling"),
    (4600.0, 40 / M_PER_H, 14.0, "drilling"),
)


def programme_inputs(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Block speed, top-drive speed and phase index at times ``t`` (piecewise constant)."""
    starts = np.array([p[0] for p in PROGRAMME])
    k = np.searchsorted(starts, t, side="right") - 1
    v = np.array([p[1] for p in PROGRAMME])[k]
    om = np.array([p[2] for p in PROGRAMME])[k]
    return v, om, k


def centred_mean(a: np.ndarray, n: int) -> np.ndarray:
    """Centred moving average over ``n`` samples (shrinking at the ends)."""
    c = np.concatenate(([0.0], np.cumsum(a)))
    i = np.arange(a.size)
    lo = np.clip(i - n // 2, 0, a.size)
    hi = np.clip(i + n - n // 2, 0, a.size)
    return (c[hi] - c[lo]) / (hi - lo)


def simulate(
    seed: int = 0, *, progress: bool = True, duration_s: float = DURATION_S
) -> dict[str, np.ndarray]:
    """Simulate the truth and the noisy sensor channels; returns arrays on the 0.01 s grid."""
    model = paper_table2()
    row = pack_params(model)
    n = round(duration_s / SAMPLE_S)
    substeps = round(SAMPLE_S / DT_PHYS_S)
    t = np.arange(1, n + 1) * SAMPLE_S
    t_mid = t - 0.5 * SAMPLE_S
    v_top, om_top, phase = programme_inputs(t_mid)
    eps = paper_time_varying_rock_energy(t_mid)
    st = LumpedState.zeros(1)
    ss = set_steady_state(
        st, 0, row, top_speed_m_per_s=v_top[0], rotary_speed_rad_per_s=om_top[0], rock_energy_pa=float(eps[0])
    )
    x0, u0 = st.x[0], st.u_top[0]
    chunks = np.array_split(np.arange(n), 55)
    rec = np.empty(n, SCHEDULE_DTYPE)
    it = chunks
    if progress:
        from tqdm.auto import tqdm

        it = tqdm(chunks, desc="case2 physics", unit="chunk")
    for idx in it:
        rec[idx] = run_schedule(
            st,
            0,
            row,
            rock_energy_pa=eps[idx],
            top_speed_m_per_s=v_top[idx],
            rotary_speed_rad_per_s=om_top[idx],
            dt_s=DT_PHYS_S,
            substeps=substeps,
        )
    x, u_top, wob, v_mean = rec["x"], rec["u_top"], rec["wob"], rec["v_mean"]
    wob_ref = ss["wob_n"]
    ws, ka = float(row["ws"]), float(row["ka"])
    dl_dyn_true = dynamic_elongation_lumped(x, u_top, ws, wob_ref, ka)
    static = static_elongation(wob_n=wob_ref)
    dl0 = static.total + float(dynamic_elongation_lumped(x0, u0, ws, wob_ref, ka))
    z_true = MD_INITIAL_M + (x - x0)
    md_meas_true = (MD_INITIAL_M - dl0) + (u_top - u0)
    rng = np.random.default_rng(seed)
    sig_md, sig_dl = 1e-2, np.sqrt(1e-3)  # the paper's R as the sensor noise
    md_meas = md_meas_true + sig_md * rng.standard_normal(n)
    y1 = md_meas - MD_INITIAL_M + static.total  # eq. (35)
    y2 = dl_dyn_true + sig_dl * rng.standard_normal(n)
    return {
        "t": t,
        "phase": phase,
        "eps": eps,
        "v_top": v_top,
        "om_top": om_top,
        "wob": wob,
        "omega": rec["omega"],
        "z_true": z_true,
        "md_meas": md_meas,
        "dl_dyn_true": dl_dyn_true,
        "dl_static": np.full(n, static.total),
        "rop_true": centred_mean(v_mean, round(1.0 / SAMPLE_S)),
        "y": np.stack([y1, y2], axis=1),
        "wob_ref": np.array(wob_ref),
    }


def run(
    out_dir: str | Path, *, seed: int = 0, progress: bool = True, duration_s: float = DURATION_S
) -> dict[str, Any]:
    """Run Case 2; write ``case2_fig3_rop.png``, ``case2_fig4_dynamic_elongation.png``, ``case2_fig5_md.png`` and
    ``summary.json``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    d = simulate(seed, progress=progress, duration_s=duration_s)
    t_sim = time.perf_counter() - t0
    kf = RopKalmanFilter(dt_s=SAMPLE_S)
    t1 = time.perf_counter()
    est = np.asarray(kf.filter(d["y"]))
    t_kf = time.perf_counter() - t1
    rop_kf = est[:, 0]
    dl_dyn_kf = est[:, 2]
    rop_true = d["rop_true"]
    rop_raw = np.gradient(d["md_meas"], SAMPLE_S)
    k1 = round(1.0 / SAMPLE_S)
    rop_raw_1s = np.full_like(rop_true, np.nan)
    rop_raw_1s[k1:] = (d["md_meas"][k1:] - d["md_meas"][:-k1]) / (k1 * SAMPLE_S)
    settle = d["t"] > 10.0  # the KF starts from x0 = 0: skip its first 10 s in the scores
    md_uncorr = d["md_meas"]
    md_corr = d["md_meas"] + d["dl_static"] + dl_dyn_kf  # eq. (24) with the KF's ΔL_dyn
    md_corr_static = d["md_meas"] + d["dl_static"]

    def rmse(a: np.ndarray, b: np.ndarray, m: np.ndarray = settle) -> float:
        ok = m & np.isfinite(a) & np.isfinite(b)
        return float(np.sqrt(np.mean((a[ok] - b[ok]) ** 2)))

    drilling = settle & np.isin(d["phase"], [i for i, p in enumerate(PROGRAMME) if p[3] == "drilling"])
    summary = {
        "case": "case2",
        "duration_s": float(d["t"][-1]),
        "samples": int(d["t"].size),
        "sample_s": SAMPLE_S,
        "dt_phys_s": DT_PHYS_S,
        "seed": seed,
        "kf": {"q_diag": np.diag(kf.Q).tolist(), "r_diag": np.diag(kf.R).tolist()},
        "rop_rmse_m_per_h": {
            "raw_differentiation_0p01s": rmse(rop_raw, rop_true) * M_PER_H,
            "raw_differentiation_1s": rmse(rop_raw_1s, rop_true) * M_PER_H,
            "kalman_filter": rmse(rop_kf, rop_true) * M_PER_H,
        },
        "rop_rmse_on_bottom_drilling_m_per_h": {
            "raw_differentiation_0p01s": rmse(rop_raw, rop_true, drilling) * M_PER_H,
            "raw_differentiation_1s": rmse(rop_raw_1s, rop_true, drilling) * M_PER_H,
            "kalman_filter": rmse(rop_kf, rop_true, drilling) * M_PER_H,
        },
        "md_error_m": {
            "uncorrected_rmse": rmse(md_uncorr, d["z_true"]),
            "static_only_rmse": rmse(md_corr_static, d["z_true"]),
            "corrected_rmse": rmse(md_corr, d["z_true"]),
            "uncorrected_mean": float(np.mean((md_uncorr - d["z_true"])[settle])),
            "corrected_mean": float(np.mean((md_corr - d["z_true"])[settle])),
        },
        "dl_dyn_rmse_m": {
            "measurement_y2": rmse(d["y"][:, 1], d["dl_dyn_true"]),
            "kalman_filter": rmse(dl_dyn_kf, d["dl_dyn_true"]),
        },
        "static_elongation_m": float(d["dl_static"][0]),
        "wob_ref_n": float(d["wob_ref"]),
        "compute_s": {"physics": t_sim, "kalman_filter": t_kf},
        "true_rop_definition": "bit axial velocity averaged over a centred 1 s window",
    }
    _figures(out, d, rop_raw, rop_kf, dl_dyn_kf, md_corr)
    write_text(out / "summary.json", json.dumps(summary, indent=2))
    return summary


def _figures(
    out: Path, d: dict, rop_raw: np.ndarray, rop_kf: np.ndarray, dl_kf: np.ndarray, md_corr: np.ndarray
) -> None:
    from drill_env.render.figures import plt_close, plt_figure

    t = d["t"]
    sl = slice(None, None, 10)  # plot at 0.1 s
    fig, axes = plt_figure(3, 1, figsize=(12, 9.5), sharex=True)
    ax = axes[0, 0]
    raw = rop_raw[sl] * M_PER_H
    ax.plot(t[sl], raw, color="0.55", lw=0.3, label="raw d(MD)/dt at 0.01 s")
    lim = float(np.nanpercentile(np.abs(raw), 99.5))
    ax.set(ylabel="ROP [m/h]", ylim=(-lim, lim),
           title="Raw derivative of the measured MD: noise swamps the signal (its own scale)")  # fmt: skip
    ax.legend(fontsize=8, loc="upper right")
    ax = axes[1, 0]
    ax.plot(t[sl], d["rop_true"][sl] * M_PER_H, "k", lw=1.2, label="true ROP (1 s mean of bit velocity)")
    ax.plot(t[sl], rop_kf[sl] * M_PER_H, "C3", lw=1.0, label="the paper's KF (kf_paper)")
    ax.set(ylabel="ROP [m/h]", title="The paper's KF (kf_paper) through drilling, tripping (±900 m/h) and connection (Fig. 3)",
           ylim=(-1200, 1200))  # fmt: skip
    ax.legend(fontsize=8, loc="upper right")
    ax = axes[2, 0]
    ax.plot(t[sl], d["rop_true"][sl] * M_PER_H, "k", lw=1.2, label="true")
    ax.plot(t[sl], rop_kf[sl] * M_PER_H, "C3", lw=1.0, label="the paper's KF (kf_paper)")
    ax.set(xlabel="time [s]", ylabel="ROP [m/h]", ylim=(-10, 80), title="Zoom on drilling ROP")
    ax.legend(fontsize=8)
    fig.tight_layout()
    savefig(fig, out / "case2_fig3_rop.png", dpi=110)
    plt_close(fig)

    fig, axes = plt_figure(1, 1, figsize=(12, 4))
    ax = axes[0, 0]
    ax.plot(t[sl], 1e3 * d["y"][sl, 1], color="0.75", lw=0.5, label="measured y2 (eq. 22 + noise)")
    ax.plot(t[sl], 1e3 * d["dl_dyn_true"][sl], "k", lw=1.0, label="true ΔL_dyn")
    ax.plot(t[sl], 1e3 * dl_kf[sl], "C3", lw=1.0, label="the paper's KF (kf_paper)")
    ax.set(xlabel="time [s]", ylabel="ΔL_dyn [mm]", title="Dynamic elongation correction (Fig. 4)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    savefig(fig, out / "case2_fig4_dynamic_elongation.png", dpi=110)
    plt_close(fig)

    fig, axes = plt_figure(3, 1, figsize=(12, 9), sharex=True)
    ax = axes[0, 0]
    ax.plot(t[sl], d["z_true"][sl], "k", lw=1.5, label="true bit depth")
    ax.plot(t[sl], d["md_meas"][sl], "C0", lw=0.8, label="measured MD (uncorrected)")
    ax.plot(t[sl], md_corr[sl], "C3--", lw=0.8, label="corrected MD (eq. 24)")
    ax.set(ylabel="depth [m]", title="Corrected MD vs true MD (Fig. 5)")
    ax.legend(fontsize=8)
    ax = axes[1, 0]
    err_u = (d["md_meas"] - d["z_true"])[sl]
    ax.plot(t[sl], err_u, "C0", lw=0.8, label="uncorrected − true")
    ax.set(ylabel="error [m]", title="MD error without correction: the string is ~15 m longer than its tally")
    ax.legend(fontsize=8)
    ax = axes[2, 0]
    err_c = (md_corr - d["z_true"])[sl]
    ax.plot(t[sl], 100 * err_c, "C3", lw=0.5, label="corrected − true")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set(xlabel="time [s]", ylabel="error [cm]",
           title=f"MD error after correction, in centimetres (RMSE {100 * float(np.sqrt(np.mean(err_c**2))):.1f} cm)")  # fmt: skip
    ax.legend(fontsize=8)
    fig.tight_layout()
    savefig(fig, out / "case2_fig5_md.png", dpi=110)
    plt_close(fig)
