"""The paper's measurement vector y = [MD̃, ΔL_dyn] (eqs. 22, 35, 38–40) from the rig's sensed channels, compiled.

* y1 = MD̃ = MD_measured − MD_initial + ΔL_static (eq. 35), with MD_measured = tally + block travel;
* y2 = ΔL_dyn from the hook load (eq. 22 with surface WOB = HL_ref − HL): (HL − (HL_ref − W_ref)) · Σ L/(EA).

The equations themselves live in :mod:`drill_env.physics.depth`; this is where the env turns one sensor sample into
the observers' input.
"""

from __future__ import annotations

import numba as nb

from drill_env.physics.depth import dynamic_elongation_hookload_c, md_tilde_c, measured_md


@nb.njit(cache=True, inline="always")
def rig_measurement(
    y_out,
    block_m,
    hookload_n,
    md_start_m,
    block_start_m,
    md_initial_m,
    dl_static_m,
    hookload_ref_n,
    wob_ref_n,
    compliance_m_per_n,
):
    """Write y = [MD̃, ΔL_dyn] of one sample into ``y_out`` (2,); NaN inputs (dropouts) give NaN entries.

    Args:
        block_m: sensed block position; hookload_n: sensed hook load; md_start_m, block_start_m: measured depth and
        block position when the depth tracking started; md_initial_m: MD_initial of eq. 35; dl_static_m: ΔL_static;
        hookload_ref_n: the off-bottom hook load the weight indicator is zeroed on; wob_ref_n: the WOB inside
        ΔL_static; compliance_m_per_n: Σ L/(EA) (1/K_a for the lumped string).
    """
    md = measured_md(md_start_m, block_m, block_start_m)
    y_out[0] = md_tilde_c(md, md_initial_m, dl_static_m)
    y_out[1] = dynamic_elongation_hookload_c(hookload_n, hookload_ref_n, wob_ref_n, compliance_m_per_n)
