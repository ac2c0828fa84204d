"""The three physics items of issue 20, before and after, as a published result (docs/physics.md §D).

``python benchmarks/bench_physics_items.py --results docs/results/physics_items.json``

1. **Elements split at survey stations** (:class:`drill_env.physics.distributed_params.DistributedConfig`
   ``split_at_stations``): the steady surface torque rotating off bottom at 10 rad/s on the 4,000 m J-well (kick-off
   800 m, end of build 1,400 m) against torque & drag, element lengths 30 / 15 / 7.5 m, without and with the split.
2. **Annular hydraulics** against the exact concentric-annulus Bingham solution
   (:func:`drill_env.physics.hydraulics.bingham_annulus_exact`): the laminar pressure gradient of the earlier
   linearised slot formula (G = 48 μ_p v̄/Δ² + 6 τ_y/Δ) and of the exact slot solution now used, 0.5 L/s to the
   onset of turbulence, for 5" pipe in 8½" and 12¼" hole and 6½" collars in 8½" hole (default mud, 20 cP, 7 Pa);
   the gradient as Q → 0 against the gel-breaking 4 τ_y/Δ; the largest jump of G between neighbouring flow rates
   over 1–80 L/s (the earlier switch at Re_a = 2100 vs the blend now).
3. **Damping that does not load the steady state**: the hook load tripping out at 0.5 m/s and the surface torque
   rotating at 120 rpm on the J-well against torque & drag, with the earlier damping on the absolute velocities
   (its steady load Σ c_m V, Σ c_t Ω added to the same equilibrium) and with the damping relative to the rig's motion.

Deterministic (no timing): ``tests/physics/test_physics_items_published.py`` recomputes the values.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from drill_env.params.geometry import physics_d5_string
from drill_env.physics import torque_drag
from drill_env.physics.distributed_params import DistributedConfig, build_distributed, j_well_trajectory
from drill_env.physics.distributed_state import DistributedState, set_steady_state
from drill_env.physics.hydraulics import (
    RE_CRITICAL,
    SLOT_EQUIVALENT_DIAMETER,
    MudRheology,
    annular_flow,
    bingham_annulus_exact,
)
from drill_env.physics.wellbore_friction import Wellbore

MU = 0.25
GEOMETRIES = (("5 in pipe in 8.5 in hole", 0.2159, 0.127), ("5 in pipe in 12.25 in hole", 0.31115, 0.127),
              ("6.5 in collars in 8.5 in hole", 0.2159, 0.1651))  # fmt: skip
RHO = 1200.0


def _jwell() -> tuple:
    traj = j_well_trajectory()
    return (
        traj,
        physics_d5_string(3800.0, 200.0, trajectory=traj),
        Wellbore(friction_cased=MU, friction_open=MU),
    )


def split_rows() -> list[list[float]]:
    """[element length m, N, torque error % without the split, with it]."""
    traj, s, wb = _jwell()
    td = torque_drag(traj, s, operation="rotating_off_bottom", friction_factor=MU).surface_torque_nm
    rows = []
    for ds in (30.0, 15.0, 7.5):
        errs, n = [], 0
        for split in (False, True):
            m = build_distributed(
                s, wellbore=wb, config=DistributedConfig(element_length_m=ds, split_at_stations=split)
            )
            st = DistributedState.for_models([m])
            out = set_steady_state(
                st, 0, m, top_speed_m_per_s=0.0, rotary_speed_rad_per_s=10.0, rock_energy_pa=None
            )
            errs.append(100.0 * (out["surface_torque_nm"] / td - 1.0))
            n = m.n_elements
        rows.append([ds, float(n), errs[0], errs[1]])
    return rows


def _old_gradient(q: float, dh: float, do: float, rh: MudRheology) -> float:
    """The earlier release's Bingham gradient: the linearised slot formula, Blasius above Re_a = 2100 (a switch)."""
    gap = dh - do
    v = q / (0.25 * math.pi * (dh * dh - do * do))
    g_lam = 48.0 * rh.plastic_viscosity_pa_s * v / gap**2 + 6.0 * rh.yield_point_pa / gap
    mu_a = rh.plastic_viscosity_pa_s + rh.yield_point_pa * gap / (8.0 * v)
    d_e = SLOT_EQUIVALENT_DIAMETER * gap
    if RHO * v * d_e / mu_a > RE_CRITICAL:
        re = RHO * v * d_e / rh.plastic_viscosity_pa_s
        return max(g_lam, 2.0 * 0.0791 * re**-0.25 * RHO * v * v / d_e)
    return g_lam


def hydraulics_rows() -> tuple[list[list], dict[str, float]]:
    """Per geometry: [name, laminar flow-rate range L/s, max |error| % old, new vs exact, old and new at 30 L/s (or
    the last laminar rate), G(Q→0)/(4 τ_y/Δ) old and new]; and the continuity figures."""
    rh = MudRheology()
    pv, yp = rh.plastic_viscosity_pa_s, rh.yield_point_pa
    rows = []
    for name, dh, do in GEOMETRIES:
        gap = dh - do
        err_old, err_new, qs = [], [], []
        for q in np.geomspace(5e-4, 0.08, 40):
            ge, _ = bingham_annulus_exact(q, dh, do, pv, yp)
            v = q / (0.25 * math.pi * (dh * dh - do * do))
            re_a = RHO * v * SLOT_EQUIVALENT_DIAMETER * gap / (ge * gap / 4.0 / (12.0 * v / gap))
            if re_a > RE_CRITICAL:
                break
            qs.append(q)
            err_old.append(100.0 * (_old_gradient(q, dh, do, rh) / ge - 1.0))
            err_new.append(100.0 * (annular_flow(q, dh, do, RHO, rh)[0] / ge - 1.0))
        g0 = 4.0 * yp / gap
        rows.append([name, 1e3 * qs[0], 1e3 * qs[-1], max(map(abs, err_old)), max(map(abs, err_new)),
                     _old_gradient(1e-7, dh, do, rh) / g0, annular_flow(1e-7, dh, do, RHO, rh)[0] / g0])  # fmt: skip
    qq = np.linspace(0.001, 0.08, 4000)
    dh, do = GEOMETRIES[0][1], GEOMETRIES[0][2]
    g_old = np.array([_old_gradient(q, dh, do, rh) for q in qq])
    g_new = np.array([annular_flow(q, dh, do, RHO, rh)[0] for q in qq])
    q30 = {"old": _old_gradient(0.03, dh, do, rh), "new": annular_flow(0.03, dh, do, RHO, rh)[0],
           "exact": bingham_annulus_exact(0.03, dh, do, pv, yp)[0]}  # fmt: skip
    cont = {
        "jump_old_pct": 100.0 * float(np.max(np.diff(g_old) / g_old[:-1])),
        "jump_new_pct": 100.0 * float(np.max(np.diff(g_new) / g_new[:-1])),
        "g30_old_err_pct": 100.0 * (q30["old"] / q30["exact"] - 1.0),
        "g30_new_err_pct": 100.0 * (q30["new"] / q30["exact"] - 1.0),
    }
    return rows, cont


def damping_values() -> dict[str, float]:
    """Tripping out at 0.5 m/s and rotating at 120 rpm on the J-well: steady hook load and surface torque against
    torque & drag, before (absolute-velocity damping: + Σ c_m V on the hook, + Σ c_t Ω on the torque, the earlier
    equilibrium) and after (relative to the rig's motion)."""
    traj, s, wb = _jwell()
    m = build_distributed(s, wellbore=wb)
    st = DistributedState.for_models([m])
    v, om = -0.5, 120.0 * 2.0 * math.pi / 60.0
    trip = torque_drag(traj, s, operation="trip_out", friction_factor=MU).hookload_n
    rot = torque_drag(traj, s, operation="rotating_off_bottom", friction_factor=MU).surface_torque_nm
    hook = set_steady_state(st, 0, m, top_speed_m_per_s=v, rotary_speed_rad_per_s=0.0, rock_energy_pa=None)[
        "hookload_n"
    ]
    torque = set_steady_state(st, 0, m, top_speed_m_per_s=0.0, rotary_speed_rad_per_s=om,
                              rock_energy_pa=None)["surface_torque_nm"]  # fmt: skip
    dh_old = (
        -float(np.sum(m.node["cam"])) * v
    )  # the absolute damping pulled with the string: + Σ c |V| on the hook
    dt_old = float(np.sum(m.node["ctm"])) * om
    return {
        "trip_hook_load_td_kn": trip / 1e3,
        "trip_damping_load_before_kn": dh_old / 1e3,
        "trip_hook_error_before_pct": 100.0 * ((hook + dh_old) / trip - 1.0),
        "trip_hook_error_after_pct": 100.0 * (hook / trip - 1.0),
        "rot_torque_td_knm": rot / 1e3,
        "rot_damping_torque_before_knm": dt_old / 1e3,
        "rot_torque_error_before_pct": 100.0 * ((torque + dt_old) / rot - 1.0),
        "rot_torque_error_after_pct": 100.0 * (torque / rot - 1.0),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", default=None, help="write a drill_env.published result file (JSON)")
    a = ap.parse_args(argv)
    srows = split_rows()
    hrows, cont = hydraulics_rows()
    damp = damping_values()
    for r in srows:
        print(f"split: {r[0]:5.1f} m, N {r[1]:.0f}: torque vs T&D {r[2]:+.3f} % -> {r[3]:+.3f} %")
    for r in hrows:
        print(f"hydraulics {r[0]}: {r[1]:.1f}-{r[2]:.1f} L/s laminar, |err| old {r[3]:.1f} %, new {r[4]:.2f} %, "
              f"G(0)/G0 {r[5]:.2f} -> {r[6]:.3f}")  # fmt: skip
    print(f"hydraulics: largest jump of G over 1-80 L/s {cont['jump_old_pct']:.1f} % -> {cont['jump_new_pct']:.2f} %; "
          f"at 30 L/s {cont['g30_old_err_pct']:+.1f} % -> {cont['g30_new_err_pct']:+.2f} % vs exact")  # fmt: skip
    print("damping: " + ", ".join(f"{k} {v:.3f}" for k, v in damp.items()))
    if a.results:
        from drill_env.published import record, table

        vals = {**cont, **damp}
        record(
            a.results, name=Path(a.results).stem,
            command="python benchmarks/bench_physics_items.py --results docs/results/physics_items.json",
            method="deterministic", values=vals, formats={k: ".2f" for k in vals},
            tables={
                "split": table(("element length [m]", "elements", "torque error, no split [%]",
                                "torque error, split at stations [%]"), srows, (".1f", ".0f", "+.3f", "+.3f")),
                "hydraulics": table(("annulus", "laminar from [L/s]", "to [L/s]", "max error before [%]",
                                     "max error now [%]", "G(Q→0) / (4τy/Δ) before", "now"), hrows,
                                    (None, ".1f", ".1f", ".1f", ".2f", ".2f", ".3f")),
            },
        )  # fmt: skip
        print(f"wrote {a.results}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
