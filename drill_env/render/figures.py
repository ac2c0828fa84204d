"""Lazy matplotlib helpers: a non-interactive backend unless a display is asked for."""

from __future__ import annotations

from typing import Any

from drill_env.atomicio import savefig


def pyplot(interactive: bool = False) -> Any:
    """Import ``matplotlib.pyplot`` lazily; Agg unless ``interactive``. Raises ImportError with an install hint."""
    try:
        import matplotlib
    except ImportError as exc:  # pragma: no cover - matplotlib is a core dependency
        raise ImportError("figures need matplotlib: pip install matplotlib") from exc
    if not interactive:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def plt_figure(nrows: int = 1, ncols: int = 1, **kw: Any) -> tuple[Any, Any]:
    """``plt.subplots`` on the Agg backend, squeezed to a 2-D axes array."""
    plt = pyplot()
    fig, axes = plt.subplots(nrows, ncols, squeeze=False, **kw)
    return fig, axes


def plt_close(fig: Any) -> None:
    pyplot().close(fig)


def _rop_and_depth_panels(ax: Any, ax_depth: Any, t: Any, col: dict[str, Any], leg: dict[str, Any]) -> None:
    """The demo's first two panels: true vs estimated ROP; the depth error before and after the correction."""
    import numpy as np

    ax.plot(t, col["rop_true_m_per_h"], color="k", lw=1.0, label="true ROP (1 s mean)")
    ax.plot(t, col["rop_est_m_per_h"], color="C1", lw=1.0, label="estimated ROP (the paper's KF, kf_paper)")
    ax.set(ylabel="ROP [m/h]", title="rate of penetration")
    ax.legend(**leg)
    ax = ax_depth
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.plot(t, np.asarray(col["md_error_uncorrected_m"]), color="C3", lw=1.0,
            label="measured MD − true bit depth\n(uncorrected)")  # fmt: skip
    ax.plot(t, np.asarray(col["md_error_corrected_m"]), color="C0", lw=0.6,
            label="corrected MD − true bit depth\n(eq. 24: static + dynamic elongation)")  # fmt: skip
    ax.set(ylabel="depth error [m]", title="depth error: the elongation correction brings it to centimetres")
    ax.legend(**leg)


def demo_figure(
    col: dict[str, Any],
    path: Any,
    *,
    title: str,
    wear_max_mm: float,
    torque_limit_knm: float,
) -> None:
    """The ``drill-env demo`` strip charts from the per-step log columns ``col`` (names as in ``demo_log.csv``).

    Panels: true vs estimated ROP; depth error (measured MD and corrected MD minus the true bit depth, each on its
    own axis, since the correction removes almost all of it); WOB setpoint and true WOB with the surface torque;
    RPM setpoint and mean bit speed with the stick-slip index; rock strength ε and bit wear, which explain the ROP
    drop in the stringer and the end of the episode.
    """
    import numpy as np

    t = np.asarray(col["time_s"]) / 60.0
    fig, axes = plt_figure(5, 1, figsize=(15, 13), sharex=True)
    leg = {"loc": "upper left", "bbox_to_anchor": (1.06, 1.0), "fontsize": 8, "borderaxespad": 0.0}
    _rop_and_depth_panels(axes[0, 0], axes[1, 0], t, col, leg)
    ax = axes[2, 0]
    (a,) = ax.plot(t, col["wob_setpoint_kn"], color="C2", lw=1.2, ls="--", label="WOB setpoint")
    (b,) = ax.plot(t, col["wob_true_kn"], color="C2", lw=0.7, alpha=0.8, label="WOB at the bit")
    ax.set_ylabel("WOB [kN]", color="C2")
    ax2 = ax.twinx()
    (c,) = ax2.plot(
        t, col["surface_torque_true_knm"], color="C4", lw=0.7, label="surface torque [kN·m], right"
    )
    d = ax2.axhline(
        torque_limit_knm, color="C4", lw=0.8, ls=":", label=f"torque limit {torque_limit_knm:.0f} kN·m"
    )
    ax2.set_ylabel("torque [kN·m]", color="C4")
    ax.set_title("weight on bit and torque")
    ax.legend(handles=[a, b, c, d], **leg)

    ax = axes[3, 0]
    (a,) = ax.plot(t, col["rpm_setpoint"], color="C5", lw=1.2, ls="--", label="RPM setpoint")
    (b,) = ax.plot(t, col["bit_speed_mean_rpm"], color="C5", lw=0.7, alpha=0.8, label="mean bit speed (1 s)")
    ax.set_ylabel("speed [rpm]", color="C5")
    ax2 = ax.twinx()
    (c,) = ax2.plot(t, col["stick_slip_index"], color="C7", lw=0.7, label="stick-slip index (right axis)")
    ax2.set_ylabel("stick-slip index [−]", color="C7")
    ax2.set_ylim(0.0, max(1.0, float(np.nanmax(col["stick_slip_index"])) * 1.05))
    ax.set_title("rotary speed and stick-slip")
    ax.legend(handles=[a, b, c], **leg)

    ax = axes[4, 0]
    (a,) = ax.plot(
        t, col["rock_energy_mpa"], color="C8", lw=1.5, label="rock intrinsic specific energy ε [MPa]"
    )
    ax.set_ylabel("ε [MPa]", color="C8")
    ax2 = ax.twinx()
    (b,) = ax2.plot(t, col["wear_flat_mm"], color="C9", lw=1.2, label="bit wear flat (right axis)")
    c = ax2.axhline(wear_max_mm, color="C9", lw=0.8, ls=":", label=f"worn out at {wear_max_mm:.0f} mm")
    ax2.set_ylabel("wear flat [mm]", color="C9")
    ax2.set_ylim(0.0, wear_max_mm * 1.1)
    ax.set_title("what the bit meets: rock strength (harder stringer → lower ROP) and wear (ends the run)")
    ax.legend(handles=[a, b, c], **leg)
    ax.set_xlabel("time [min]")
    fig.suptitle(title)
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 0.98))
    savefig(fig, path, dpi=90)
    plt_close(fig)
