"""Case 1 of the paper (§5.1, Figure 2): MD correction of a 5000 m string over 10 s.

Static elongation from Table 1 (:func:`drill_env.physics.static_elongation`) at the steady WOB of the dynamic model;
dynamic elongation from the Table 2 lumped model (M = 3.4e4 kg) through paper eq. (22) with the fluctuating bit force
only, ΔL_dyn = −(W − W_ref) L/(E A) (sign per docs/physics.md); corrected length = nominal + ΔL_static + ΔL_dyn (eq. 24).

As in the paper the string starts from rest with the bit on a flat bottom ("initial conditions set to zero") while
the block and the top drive start at V0 and Ω0, so the 10 s show the start-up transient: WOB building up, the
first torsional wind-up and the axial/torsional oscillation that follows. The paper's Euler step of 0.01 s is run
next to a converged step (1e-3 s, checked against 2.5e-4 s).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.atomicio import savefig, write_text
from drill_env.params import LumpedModel, paper_table1_string, paper_table2
from drill_env.physics.bitrock import steady_state
from drill_env.physics.depth import dynamic_elongation_from_force, string_compliance_m_per_n
from drill_env.physics.lumped import LumpedState, pack_params, run_schedule
from drill_env.physics.static_elongation import static_elongation

NOMINAL_LENGTH_M = 5000.0
V0_M_PER_S = 0.01  # [m/s] 36 m/h
OMEGA0_RAD_PER_S = 10.0  # [rad/s] 95.5 rpm
CONVERGENCE_WINDOW_S = 3.0  # [s] start-up window before the chaotic stick-slip/bounce regime
ROCK_ENERGY_PA = 60e6  # [Pa] mid-range of the paper's 0–110 MPa


def set_rest_on_bottom(state: LumpedState, i: int, params_row: np.ndarray) -> None:
    """String at rest hanging with the bit just touching a flat hole bottom at X = 0 (zero WOB, zero torque)."""
    state.x[i] = state.v[i] = state.phi[i] = state.omega[i] = 0.0
    state.u_top[i] = -params_row["ws"] / params_row["ka"]
    state.theta_top[i] = 0.0
    state.surf[i, :] = 0.0
    state.last_old[i] = 0.0
    state.phi_max[i] = 0.0
    state.wob[i] = state.tob[i] = 0.0


def simulate_startup(
    model: LumpedModel, dt_s: float, duration_s: float = 10.0, sample_s: float = 0.01
) -> dict:
    """Start-up from rest for ``duration_s``; samples every ``sample_s`` (a multiple of ``dt_s``)."""
    substeps = max(1, round(sample_s / dt_s))
    k = round(duration_s / (substeps * dt_s))
    row = pack_params(model)
    st = LumpedState.zeros(1)
    set_rest_on_bottom(st, 0, row)
    rec = run_schedule(
        st,
        0,
        row,
        rock_energy_pa=np.full(k, ROCK_ENERGY_PA),
        top_speed_m_per_s=np.full(k, V0_M_PER_S),
        rotary_speed_rad_per_s=np.full(k, OMEGA0_RAD_PER_S),
        dt_s=dt_s,
        substeps=substeps,
    )
    t = np.arange(1, k + 1) * substeps * dt_s
    return {"t": t, "wob": rec["wob"], "tob": rec["tob"], "omega": rec["omega"], "x": rec["x"]}


def run(out_dir: str | Path, *, progress: bool = True, string: str = "lumped") -> dict[str, Any]:
    """Run Case 1; write ``case1_md_correction.png`` (Figure 2 and the static terms) and ``summary.json``.

    ``string="distributed"`` adds the same start-up on the distributed string (:func:`run_distributed`: its
    integrated strain beside the paper's lumped formula) as the summary's ``distributed`` entry."""
    if string not in ("lumped", "distributed"):
        raise ValueError(f"string must be 'lumped' or 'distributed', got {string!r}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    model = paper_table2()
    ss = steady_state(V0_M_PER_S, OMEGA0_RAD_PER_S, ROCK_ENERGY_PA, model.bit)
    wob_ref = ss["wob_n"]
    static = static_elongation(wob_n=wob_ref)
    compliance = string_compliance_m_per_n(paper_table1_string())
    runs = {}
    dts = {"euler_0p01": 0.01, "converged_1e-3": 1e-3, "reference_2p5e-4": 2.5e-4}
    it = dts.items()
    if progress:
        from tqdm.auto import tqdm

        it = tqdm(list(it), desc="case1", unit="run")
    for name, dt in it:
        r = simulate_startup(model, dt)
        r["dl_dyn"] = dynamic_elongation_from_force(r["wob"], wob_ref, compliance)
        runs[name] = r
    t = runs["converged_1e-3"]["t"]

    def band(a: np.ndarray) -> dict[str, float]:
        return {
            "min_m": float(a.min()),
            "max_m": float(a.max()),
            "mean_m": float(a.mean()),
            "std_m": float(a.std()),
        }

    # Once stick-slip and bounce set in (after ~4 s) the motion is chaotic: trajectories at different dt part
    # pointwise however small dt is, so convergence is judged on the smooth start-up window and, over the whole
    # run, on the statistics of ΔL_dyn (mean, standard deviation).
    early = t <= CONVERGENCE_WINDOW_S
    ref = runs["reference_2p5e-4"]["dl_dyn"]

    def err(name: str) -> float:
        return float(np.abs(runs[name]["dl_dyn"][early] - ref[early]).max())

    def std_rel(name: str) -> float:
        return float(abs(runs[name]["dl_dyn"].std() - ref.std()) / ref.std())

    conv_err, euler_err = err("converged_1e-3"), err("euler_0p01")
    total = {k: static.total + r["dl_dyn"] for k, r in runs.items()}
    summary = {
        "case": "case1",
        "nominal_length_m": NOMINAL_LENGTH_M,
        "duration_s": 10.0,
        "inputs": {
            "v0_m_per_s": V0_M_PER_S,
            "omega0_rad_per_s": OMEGA0_RAD_PER_S,
            "rock_energy_pa": ROCK_ENERGY_PA,
            "wob_ref_n": wob_ref,
            "string_compliance_m_per_n": compliance,
            "mass_kg": model.string.mass_kg,
        },
        "static_m": static.as_dict(),
        "dynamic_elongation_m": {k: band(r["dl_dyn"]) for k, r in runs.items()},
        "total_correction_m": {k: band(v) for k, v in total.items()},
        "corrected_length_final_m": {k: float(NOMINAL_LENGTH_M + v[-1]) for k, v in total.items()},
        "dt_convergence": {
            "window_s": CONVERGENCE_WINDOW_S,
            "max_abs_diff_dl_dyn_1e-3_vs_2p5e-4_m": conv_err,
            "max_abs_diff_dl_dyn_euler_0p01_vs_2p5e-4_m": euler_err,
            "std_rel_diff_1e-3_vs_2p5e-4": std_rel("converged_1e-3"),
            "std_rel_diff_euler_0p01_vs_2p5e-4": std_rel("euler_0p01"),
        },
    }
    _figures(out, t, runs, static, total)
    if string == "distributed":
        summary["distributed"] = run_distributed(out)
    write_text(out / "summary.json", json.dumps(summary, indent=2))
    return summary


RUN_LABELS = {
    "euler_0p01": "Euler, Δt = 0.01 s (the paper's step)",
    "converged_1e-3": "semi-implicit Euler, Δt = 1 ms",
    "reference_2p5e-4": "reference, Δt = 0.25 ms",
}


def _off_bottom(ax: Any, t: np.ndarray, wob: np.ndarray) -> Any:
    """Grey stripes where the bit is off bottom (W = 0: bounce) in the 1 ms run; returns the legend handle."""
    return ax.fill_between(
        t, 0.0, 1.0, where=wob <= 0.0, transform=ax.get_xaxis_transform(), color="0.85", lw=0, step="mid",
        label="bit off bottom (W = 0, 1 ms run): ΔL_dyn at its ceiling W_ref·L/(EA)",
    )  # fmt: skip


def _figures(out: Path, t: np.ndarray, runs: dict, static: Any, total: dict) -> None:
    from drill_env.render.figures import plt_close, plt_figure

    conv = runs["converged_1e-3"]
    fig, axes = plt_figure(2, 2, figsize=(13, 8.5))
    ax = axes[0, 0]
    ax.axhline(NOMINAL_LENGTH_M, color="k", lw=1.5, label="nominal length (pipe tally)")
    for k, style in (("euler_0p01", "--"), ("converged_1e-3", "-")):
        r = runs[k]
        ax.plot(r["t"], NOMINAL_LENGTH_M + total[k], style, lw=1.0, label=f"corrected: {RUN_LABELS[k]}")
    ax.set(xlabel="time [s]", ylabel="string length [m]", title="Nominal vs corrected string length (Fig. 2)")
    ax.legend(fontsize=8, loc="center right")
    ax = axes[0, 1]
    terms = static.as_dict()
    names = [n for n in ("tension", "drag", "ballooning", "thermal", "total") if n in terms]
    vals = [terms[n] for n in names]
    ax.bar(names, vals, color=["C0", "C1", "C2", "C3", "k"][: len(names)])
    for i, v in enumerate(vals):
        ax.text(i, v, f"{v:.3f}", ha="center", va="bottom" if v >= 0 else "top", fontsize=8)
    ax.set(ylabel="elongation [m]", title="Static elongation terms at the steady WOB (Table 1, eqs. 10–13)")
    ax = axes[1, 0]
    h = [_off_bottom(ax, conv["t"], conv["wob"])]
    for k, style, lw in (
        ("euler_0p01", "--", 0.8),
        ("converged_1e-3", "-", 1.0),
        ("reference_2p5e-4", ":", 1.0),
    ):
        r = runs[k]
        (ln,) = ax.plot(r["t"], 1e3 * r["dl_dyn"], style, lw=lw, label=RUN_LABELS[k])
        h.append(ln)
    ax.set(xlabel="time [s]", ylabel="ΔL_dyn [mm]", title="Dynamic elongation (eq. 22, fluctuating W only)")
    ax.legend(handles=h, fontsize=8, loc="lower left")
    ax = axes[1, 1]
    h = [_off_bottom(ax, conv["t"], conv["wob"])]
    tot = total["converged_1e-3"]
    (a,) = ax.plot(conv["t"], tot, lw=1.0, label="total ΔL = ΔL_static + ΔL_dyn (1 ms run)")
    b = ax.axhline(
        static.total, color="k", ls="--", lw=1.0, label=f"static part ΔL_static = {static.total:.3f} m"
    )
    lo, hi = float(conv["dl_dyn"].min()), float(conv["dl_dyn"].max())
    ax.set(
        xlabel="time [s]", ylabel="correction added to MD [m]",
        title=f"Total MD correction (eq. 24); dynamic part {lo:+.2f} … {hi:+.2f} m",
    )  # fmt: skip
    ax.legend(handles=[a, b, *h], fontsize=8, loc="lower left")
    fig.tight_layout()
    savefig(fig, out / "case1_md_correction.png", dpi=110)
    plt_close(fig)


def run_distributed(out_dir: str | Path, *, dt_s: float = 1e-3, duration_s: float = 10.0) -> dict[str, Any]:
    """Case 1 on the distributed string (``drill-env reproduce case1 --string distributed``).

    The 5,000 m vertical string of docs/physics.md §D.5 (4,800 m of 5" pipe over 200 m of 6.5" collars, 30 m elements,
    5 % mud damping at the first modes) with the Table 2 bit starts as the paper's Case 1 does: at rest, hanging,
    the bit just touching a flat bottom, while the block and the top drive start at V0 and Ω0. The dynamic
    elongation is the string's integrated strain u(L) − u(0) minus its value in steady drilling at V0, Ω0 (docs/physics.md
    §D.3), beside the paper's lumped formula eq. 22, ΔL_dyn = −(W − W_ref) L/(EA), applied to the bit's WOB (what
    Case 1 does) and to the surface WOB from the hook load (what a rig can apply). Writes
    ``case1_distributed_elongation.png``; returns the summary's ``distributed`` entry.
    """
    from drill_env.params.geometry import physics_d5_string
    from drill_env.physics.distributed import step_batch_distributed
    from drill_env.physics.distributed_check import check_dt
    from drill_env.physics.distributed_params import build_distributed
    from drill_env.physics.distributed_state import DistributedState, set_steady_state, stack_models

    out = Path(out_dir)
    string = physics_d5_string()
    model = build_distributed(string, paper_table2().bit)
    check_dt(dt_s, model, ROCK_ENERGY_PA, 4.0 * OMEGA0_RAD_PER_S)
    params, grid = stack_models([model])
    ref = DistributedState.for_models([model])
    ss = set_steady_state(ref, 0, model, top_speed_m_per_s=V0_M_PER_S, rotary_speed_rad_per_s=OMEGA0_RAD_PER_S,
                          rock_energy_pa=ROCK_ENERGY_PA)  # fmt: skip
    st = DistributedState.for_models([model])
    hang = set_steady_state(st, 0, model, top_speed_m_per_s=0.0, rotary_speed_rad_per_s=0.0, rock_energy_pa=None,
                            clearance_m=0.0)  # fmt: skip
    every = max(1, round(0.01 / dt_s))
    rec = step_batch_distributed(
        st, params, grid, rock_energy_pa=np.array([ROCK_ENERGY_PA]), top_speed_m_per_s=np.array([V0_M_PER_S]),
        rotary_speed_rad_per_s=np.array([OMEGA0_RAD_PER_S]), dt_s=dt_s, n_steps=round(duration_s / dt_s),
        record_every=every,
    )[0]  # fmt: skip
    t = np.arange(1, rec.shape[0] + 1) * every * dt_s
    wob, hook, elong = rec[:, 4], rec[:, 6], rec[:, 8]
    compliance = string_compliance_m_per_n(string)
    wob_ref = ss["wob_n"]
    strain = elong - ss["elongation_m"]
    formula_bit = dynamic_elongation_from_force(wob, wob_ref, compliance)
    wob_surface = hang["hookload_n"] - hook  # off-bottom minus on-bottom hook load
    formula_surface = dynamic_elongation_from_force(wob_surface, wob_ref, compliance)
    c_axial = float(np.min(model.wave_speed_axial))
    late = t >= 2.0  # after the wave's first round trip

    def band(a: np.ndarray) -> dict[str, float]:
        return {"min_m": float(a.min()), "max_m": float(a.max()), "std_m": float(a[late].std())}

    res = {
        "string": "docs/physics.md §D.5: 4,800 m 5in pipe + 200 m 6.5in collars, vertical",
        "n_elements": model.n_elements,
        "dt_s": dt_s,
        "wob_ref_n": wob_ref,
        "elongation_steady_m": ss["elongation_m"],
        "axial_travel_time_s": float(np.sum(model.element["ds"] / model.wave_speed_axial)),
        "min_axial_wave_speed_m_per_s": c_axial,
        "dl_dyn_integrated_strain_m": band(strain),
        "dl_dyn_eq22_bit_wob_m": band(formula_bit),
        "dl_dyn_eq22_surface_wob_m": band(formula_surface),
        "rms_eq22_bit_minus_strain_m": float(np.sqrt(np.mean((formula_bit - strain)[late] ** 2))),
        "rms_eq22_surface_minus_strain_m": float(np.sqrt(np.mean((formula_surface - strain)[late] ** 2))),
        "bit_off_bottom_fraction": float(np.mean(wob <= 0.0)),
    }
    _figure_distributed(out / "case1_distributed_elongation.png", t, wob, wob_surface, strain, formula_bit,
                        formula_surface, res)  # fmt: skip
    return res


def _figure_distributed(
    path: Path, t: np.ndarray, wob: np.ndarray, wob_surface: np.ndarray, strain: np.ndarray, formula_bit: np.ndarray,
    formula_surface: np.ndarray, res: dict[str, Any],
) -> None:  # fmt: skip
    from drill_env.render.figures import plt_close, plt_figure

    fig, axes = plt_figure(2, 1, figsize=(11, 7.5))
    axes = axes[:, 0]
    ax = axes[0]
    ax.plot(t, wob / 1e3, lw=0.8, color="C3", label="WOB at the bit")
    ax.plot(t, wob_surface / 1e3, lw=1.2, color="C0", label="surface WOB (off-bottom − on-bottom hook load)")
    ax.axhline(res["wob_ref_n"] / 1e3, color="k", ls="--", lw=0.8, label="steady WOB W_ref")
    ax.set(ylabel="WOB [kN]", title=f"Case 1 on the distributed string ({res['n_elements']} elements, 5,000 m): "
           f"the hook load sees the bit {res['axial_travel_time_s']:.2f} s later, smoothed")  # fmt: skip
    ax.legend(fontsize=8, loc="upper right")
    ax = axes[1]
    ax.plot(t, 1e3 * formula_bit, lw=0.7, color="C3", label="paper eq. 22 on the bit's WOB (Case 1)")
    ax.plot(t, 1e3 * formula_surface, lw=1.0, color="C0", label="paper eq. 22 on the surface WOB")
    ax.plot(t, 1e3 * strain, lw=1.6, color="k", label="integrated strain u(L) − u(0) − steady value")
    ax.set(xlabel="time [s]", ylabel="ΔL_dyn [mm]",
           title=f"Dynamic elongation: RMS of eq. 22 − strain after 2 s: bit WOB "
                 f"{1e3 * res['rms_eq22_bit_minus_strain_m']:.0f} mm, surface WOB "
                 f"{1e3 * res['rms_eq22_surface_minus_strain_m']:.0f} mm")  # fmt: skip
    ax.legend(fontsize=8, loc="lower right")
    for a in axes:
        a.grid(alpha=0.3)
    fig.tight_layout()
    savefig(fig, path, dpi=110)
    plt_close(fig)
