"""The env replaying a real log's own WOB/RPM schedule over the scenario calibrated on that log.

:func:`replay_schedule` drives :class:`drill_env.envs.DrillingEnv` with the log's WOB and RPM setpoints **by
depth**: at every control step the setpoints are the log's medians in the layer the model's bit is drilling
(:meth:`drill_env.io.scenario_from_log.LogCalibration.schedule`, or the ``[schedule]`` of a scenario TOML), so the
model's ROP and the log's ROP are compared at the same depth although the model drills the interval in its own
time. The model's ROP per layer is the mean true ROP of the steps that ended in the layer (the full dynamics:
autodriller, string, bit–rock law, not the steady state). The rig is set up for the log: WOB and RPM ranges that
hold the schedule, the bit's wear switched off (the calibration assumed a constant wear flat: Table 2's l), the
torque trip at 10 × the torque limit (the log's string was drilling, not stalled), the initial setpoints the
schedule's first ones. A bit stuck in the stick phase for ``stall_s`` is freed as a driller would, by picking up
off bottom (WOB setpoint 0: the autodriller lifts the bit until the weight indicator reads zero and the bit spins
free) for ``recover_wob_s``, then goes back to the schedule (counted in the notes). (Slacking off to the WOB range's
low end, 10 kN, without leaving bottom did not free it on the Volve F-9 A profile: the bit stayed stuck at 967 m for
the last 125 h of model time, until the episode's time ran out.)

The profile was fitted to the same log, so this comparison is in-sample for ε: it shows how the env's dynamics
reproduce the steady state the profile was fitted to; the calibration's held-out check is
:attr:`~drill_env.io.scenario_from_log.LogCalibration.within_10pct_test`. Pearson correlation and the share of
layers within 10 % are returned, with the steady-state prediction at the same setpoints (docs/physics.md §A.4 (ii),
paper eqs. 18–19) beside the env's ROP.

:func:`plot_schedule_replay` draws ε(depth), the schedule, and model vs log ROP over depth.
"""

from __future__ import annotations

import csv
import math
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["ScheduleReplay", "plot_schedule_replay", "replay_schedule"]


@dataclass(frozen=True)
class ScheduleReplay:
    """What :func:`replay_schedule` returns.

    Attributes:
        depth_m, time_s, rop_m_per_h, wob_setpoint_kn, rpm_setpoint, rock_energy_mpa: per control step (depth below
            the section start at the end of the step).
        layer_depth_m: tops of the schedule's layers that the model drilled through.
        rop_log_m_per_h, rop_model_m_per_h, rop_steady_m_per_h: per such layer: the log's median ROP, the env's mean
            ROP, the steady-state ROP at the layer's setpoints and ε.
        corr: Pearson correlation of the env's and the log's ROP over the layers.
        within_10pct: share of layers where the env's ROP is within 10 % of the log's.
        corr_steady: the same correlation for the steady-state ROP.
        cpu_s: CPU time of the replay. # [s]
        notes: what limited the replay (end of the interval, episode end).
    """

    depth_m: np.ndarray
    time_s: np.ndarray
    rop_m_per_h: np.ndarray
    wob_setpoint_kn: np.ndarray
    rpm_setpoint: np.ndarray
    rock_energy_mpa: np.ndarray
    layer_depth_m: np.ndarray
    rop_log_m_per_h: np.ndarray
    rop_model_m_per_h: np.ndarray
    rop_steady_m_per_h: np.ndarray
    corr: float
    within_10pct: float
    corr_steady: float
    cpu_s: float
    notes: tuple[str, ...] = ()

    def summary(self) -> dict[str, Any]:
        return {
            "n_steps": int(self.depth_m.size),
            "drilled_m": float(self.depth_m[-1]) if self.depth_m.size else 0.0,
            "model_time_h": float(self.time_s[-1] / 3600.0) if self.time_s.size else 0.0,
            "n_layers_compared": int(self.layer_depth_m.size),
            "corr_rop_model_vs_log": self.corr,
            "layers_within_10pct": self.within_10pct,
            "corr_rop_steady_vs_log": self.corr_steady,
            "rop_log_mean_m_per_h": float(np.mean(self.rop_log_m_per_h))
            if self.layer_depth_m.size
            else math.nan,
            "rop_model_mean_m_per_h": float(np.mean(self.rop_model_m_per_h))
            if self.layer_depth_m.size
            else math.nan,
            "cpu_s": self.cpu_s,
            "notes": list(self.notes),
        }

    def write_csv(self, path: str | Path) -> Path:
        """One row per compared layer: depth_m, rop_log_m_per_h, rop_model_m_per_h, rop_steady_m_per_h."""
        p = Path(path)
        from drill_env.atomicio import atomic_open

        with atomic_open(p, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["depth_m", "rop_log_m_per_h", "rop_model_m_per_h", "rop_steady_m_per_h"])
            for row in zip(
                self.layer_depth_m,
                self.rop_log_m_per_h,
                self.rop_model_m_per_h,
                self.rop_steady_m_per_h,
                strict=True,
            ):
                w.writerow([f"{x:.6g}" for x in row])
        return p


def _corr(a: np.ndarray, b: np.ndarray) -> float:
    if a.size < 3 or np.std(a) == 0.0 or np.std(b) == 0.0:
        return math.nan
    return float(np.corrcoef(a, b)[0, 1])


def _schedule_arrays(schedule: dict[str, Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(depth, WOB, RPM, log ROP) of a schedule, checked: one length, depths increasing, every value finite."""
    z = np.asarray(schedule["depth_m"], dtype=np.float64)
    wob = np.asarray(schedule["wob_n"], dtype=np.float64)
    rpm = np.asarray(schedule["rpm"], dtype=np.float64)
    rop_log = np.asarray(schedule["rop_m_per_h"], dtype=np.float64)
    if z.size == 0 or not (z.size == wob.size == rpm.size == rop_log.size):
        raise ValueError(
            "replay_schedule: schedule depth_m, wob_n, rpm, rop_m_per_h must be non-empty, one length"
        )
    if np.any(np.diff(z) <= 0) or not np.all(np.isfinite(np.r_[z, wob, rpm, rop_log])):
        raise ValueError(
            "replay_schedule: schedule depth_m must be strictly increasing and every value finite"
        )
    return z, wob, rpm, rop_log


def _replay_config(
    base: Any, scenario: Any, sched: tuple[np.ndarray, ...], end: float, control_period_s: float
) -> Any:
    """The env config of a replay: no wear, no torque trip, setpoint ranges that hold the log's, time enough for
    the interval at a third of the log's slowest layer ROP (within the scenario's 7-day cap)."""
    _, wob, rpm, rop_log = sched
    rig = base.rig
    rig = replace(
        rig,
        wear=replace(rig.wear, wear_coeff_m_per_n_m=0.0),
        torque_trip_factor=10.0,  # the log's string was not stalled: do not end the replay at 1.5 x the limit
        wob_range_n=(
            0.0,  # a stalled bit is picked up off bottom: WOB setpoint 0
            max(rig.wob_range_n[1], float(wob.max()) * 1.05),
        ),
        rpm_range=(min(rig.rpm_range[0], float(rpm.min())), max(rig.rpm_range[1], float(rpm.max()) * 1.05)),
    )
    t_need = float(np.clip(3.0 * end / max(float(np.min(rop_log)), 0.5) * 3600.0, 600.0, 7 * 86400.0))
    sc = replace(scenario, duration_s=t_need, connection_interval_s=0.0)
    return base.with_(
        scenario=sc,
        rig=rig,
        control_period_s=control_period_s,
        initial_wob_n=float(np.clip(wob[0], *rig.wob_range_n)),
        initial_rpm=float(np.clip(rpm[0], *rig.rpm_range)),
    )


def _drive(env: Any, cfg: Any, sched: tuple[np.ndarray, ...], end: float, times: tuple[float, float, float],
           seed: int) -> tuple[np.ndarray, list[str]]:  # fmt: skip
    """Step the env with the schedule's setpoints by depth to ``end``; ``times`` = (control period, stall,
    recovery) [s]. Returns the rows (depth, time, ROP, WOB setpoint, RPM setpoint, ε) and the notes."""
    from drill_env.envs.spaces import setpoints_to_action

    z, wob, rpm, _ = sched
    period, stall_s, recover_wob_s = times
    _, info = env.reset(seed=seed)
    x0 = float(info["bit_depth_true_m"])
    rows: list[tuple[float, ...]] = []
    notes: list[str] = []
    depth = 0.0
    stalled_s, recover_s, n_stalls = 0.0, 0.0, 0
    while depth < end:
        j = max(int(np.searchsorted(z, depth, side="right")) - 1, 0)
        w_set = 0.0 if recover_s > 0.0 else wob[j]  # a stalled bit: the driller picks up off bottom
        _, _, term, trunc, info = env.step(setpoints_to_action(w_set, rpm[j], cfg))
        depth = float(info["bit_depth_true_m"]) - x0
        recover_s = max(recover_s - period, 0.0)
        stalled_s = stalled_s + period if info["bit_speed_max_rpm"] < 1.0 else 0.0
        if stalled_s >= stall_s and recover_s == 0.0:
            n_stalls, recover_s, stalled_s = n_stalls + 1, recover_wob_s, 0.0
        rows.append((depth, float(info["time_s"]), float(info["rop_true_m_per_h"]), float(info["wob_setpoint_kn"]),
                     float(info["rpm_setpoint"]), float(info["rock_energy_mpa"])))  # fmt: skip
        if term or trunc:
            why = (
                "bit worn out" if info.get("worn_out") else ("torque stall" if term else "episode time limit")
            )
            notes.append(f"stopped at {depth:.1f} m of {end:.1f} m: {why}")
            break
    if n_stalls:
        notes.append(
            f"{n_stalls} stalls (bit stuck for {stall_s:g} s): picked up off bottom (WOB setpoint 0) for "
            f"{recover_wob_s:g} s each, then the schedule again"
        )
    return np.array(rows, dtype=np.float64).reshape(-1, 6), notes


def replay_schedule(
    scenario: Any,
    schedule: dict[str, Any],
    *,
    control_period_s: float = 10.0,
    max_depth_m: float | None = None,
    seed: int = 0,
    config: Any = None,
    stall_s: float = 30.0,
    recover_wob_s: float = 60.0,
) -> ScheduleReplay:
    """Drive the env with the log's WOB/RPM by depth over ``scenario`` (module docstring).

    Args:
        scenario: a :class:`~drill_env.scenario.Scenario` with a formation (e.g. ``Scenario.from_log``).
        schedule: ``depth_m`` (layer tops below the section start, ascending), ``wob_n``, ``rpm``, ``rop_m_per_h``.
        control_period_s: env step, in [0.01, 60] s (a whole multiple of the sensor period). # [s]
        max_depth_m: stop after this many metres (default: the schedule's last layer + one layer). # [m]
        seed: the env's seed (sensor noise).
        config: a :class:`~drill_env.envs.config.DrillingEnvConfig` to start from (default the paper's).
        stall_s, recover_wob_s: a bit stuck (stick phase, bit speed < 1 rpm over whole steps) for ``stall_s`` is
            freed as a driller would: picked up off bottom (WOB setpoint 0) for ``recover_wob_s``, then the
            schedule again (counted in the notes). # [s]
    """
    from drill_env.envs.config import DrillingEnvConfig
    from drill_env.envs.drilling import DrillingEnv
    from drill_env.io.scenario_from_log import steady_rop
    from drill_env.params._validate import positive
    from drill_env.physics.bitrock import wear_flat_friction

    positive("replay_schedule", "stall_s", stall_s, "s")
    positive("replay_schedule", "recover_wob_s", recover_wob_s, "s")
    if scenario.formation is None:
        raise ValueError("replay_schedule: the scenario needs a formation (not a randomised one)")
    sched = z, wob, rpm, rop_log = _schedule_arrays(schedule)
    dz = float(np.median(np.diff(z))) if z.size > 1 else 1.0
    end = float(max_depth_m) if max_depth_m is not None else float(z[-1] + dz)
    if not end > 0:
        raise ValueError(f"replay_schedule: max_depth_m must be > 0 m, got {max_depth_m!r}")
    cfg = _replay_config(
        config if config is not None else DrillingEnvConfig(), scenario, sched, end, control_period_s
    )
    env = DrillingEnv(cfg)
    t0 = time.process_time()
    arr, notes = _drive(env, cfg, sched, end, (control_period_s, stall_s, recover_wob_s), seed)
    cpu = time.process_time() - t0
    env.close()
    d = arr[:, 0]
    k = np.searchsorted(z, d, side="right") - 1
    keep, model = [], []
    for j in range(z.size):
        m = (k == j) & (d < z[j] + dz)
        if m.any():
            keep.append(j)
            model.append(float(np.mean(arr[m, 2])))
    ki = np.asarray(keep, dtype=np.int64)
    model_a = np.asarray(model, dtype=np.float64)
    b = cfg.model.bit
    wf, _, _ = wear_flat_friction(b.contact_strength_pa, b.radius_m, b.wear_flat_m, b.friction_mu, b.gamma)
    eps = np.array(
        [scenario.formation.layers[int(i)].rock_energy_pa for i in scenario.formation.index_at(z[ki])]
    )
    steady = steady_rop(wob[ki], rpm[ki] * 2.0 * math.pi / 60.0, eps, b, wf) * 3600.0
    log_k = rop_log[ki]
    within = float(np.mean(np.abs(model_a / log_k - 1.0) < 0.1)) if ki.size else math.nan
    return ScheduleReplay(
        depth_m=d, time_s=arr[:, 1], rop_m_per_h=arr[:, 2], wob_setpoint_kn=arr[:, 3], rpm_setpoint=arr[:, 4],
        rock_energy_mpa=arr[:, 5], layer_depth_m=z[ki], rop_log_m_per_h=log_k, rop_model_m_per_h=model_a,
        rop_steady_m_per_h=steady, corr=_corr(model_a, log_k), within_10pct=within,
        corr_steady=_corr(steady, log_k), cpu_s=cpu, notes=tuple(notes),
    )  # fmt: skip


def _break_at_gaps(
    z: np.ndarray, *ys: np.ndarray, factor: float = 3.0
) -> tuple[np.ndarray, list[np.ndarray]]:
    """``z`` and ``ys`` with a NaN row inserted wherever the depth step exceeds ``factor`` × its median: a line
    plot then shows a gap in the log (an interval without steady samples) instead of a straight line across it."""
    z = np.asarray(z, dtype=float)
    if z.size < 3:
        return z, [np.asarray(y, dtype=float) for y in ys]
    dz = np.diff(z)
    cut = np.flatnonzero(dz > factor * max(float(np.median(dz)), 1e-9)) + 1
    return np.insert(z, cut, np.nan), [np.insert(np.asarray(y, dtype=float), cut, np.nan) for y in ys]


def plot_schedule_replay(
    rep: ScheduleReplay,
    path: str | Path,
    *,
    scenario: Any,
    schedule: dict[str, Any],
    depth0_m: float = 0.0,
    title: str = "",
    eps_samples: tuple[np.ndarray, np.ndarray] | None = None,
) -> Path:
    """Three panels over depth: ε profile (and the per-sample ε_W when given as (depth below start, ε [Pa])), the
    log's WOB/RPM schedule, ROP of the log, the env and the steady state. ``depth0_m`` labels absolute depth."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tops = scenario.formation.tops_m
    eps = np.array([ly.rock_energy_pa for ly in scenario.formation.layers]) / 1e6
    fig, ax = plt.subplots(3, 1, figsize=(10, 9.5), sharex=True, constrained_layout=True)
    if eps_samples is not None:
        ax[0].plot(
            eps_samples[0] + depth0_m, eps_samples[1] / 1e6, ".", ms=2, color="0.65", label="per-sample ε_W"
        )
    ax[0].step(np.r_[tops, tops[-1] + (tops[-1] - tops[-2] if tops.size > 1 else 1.0)] + depth0_m,
               np.r_[eps, eps[-1]], where="post", color="C0", lw=1.2, label="scenario ε (layer median)")  # fmt: skip
    ax[0].axhline(400, color="C3", ls=":", lw=1, label="model's ε limit 400 MPa")
    ax[0].set_ylabel("ε [MPa]")
    ax[0].set_yscale("log")
    ax[0].legend(loc="lower right", fontsize=8)
    z = np.asarray(schedule["depth_m"]) + depth0_m
    ax[1].plot(z, np.asarray(schedule["wob_n"]) / 1e3, ".", ms=3, color="C2", label="WOB (log, per layer)")
    ax[1].set_ylabel("WOB [kN]", color="C2")
    a2 = ax[1].twinx()
    a2.plot(z, schedule["rpm"], ".", ms=3, color="C4", label="RPM (log, per layer)")
    a2.set_ylabel("RPM [rpm]", color="C4")
    ax[1].set_title("the log's WOB/RPM schedule, replayed by depth", fontsize=9)
    rpm = np.asarray(schedule["rpm"], dtype=float)
    if (
        rpm.size and np.isfinite(rpm).any()
    ):  # an axis of at least 20 rpm: a constant RPM is not a 0.2 rpm swing
        mid, half = float(np.nanmedian(rpm)), max(10.0, 0.55 * float(np.nanmax(rpm) - np.nanmin(rpm)))
        a2.set_ylim(max(0.0, mid - half), mid + half)
    zl, (rop_log, rop_env, rop_ss) = _break_at_gaps(
        rep.layer_depth_m + depth0_m, rep.rop_log_m_per_h, rep.rop_model_m_per_h, rep.rop_steady_m_per_h
    )
    ax[2].plot(zl, rop_log, "-", lw=0.9, color="k", label="log ROP (layer median)")
    ax[2].plot(zl, rop_env, "-", lw=0.9, color="C1", label=f"env ROP (r = {rep.corr:.2f})")
    ax[2].plot(zl, rop_ss, ":", lw=0.9, color="C0",
               label=f"steady state at the setpoints (r = {rep.corr_steady:.2f})")  # fmt: skip
    ax[2].set_ylabel("ROP [m/h]")
    ax[2].set_xlabel("depth [m]" if depth0_m else "depth below the section start [m]")
    ax[2].legend(
        loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=3, fontsize=8, frameon=False
    )  # not on data
    hi = np.nanpercentile(np.r_[rep.rop_log_m_per_h, rep.rop_model_m_per_h], 99) if zl.size else 1.0
    ax[2].set_ylim(0, 1.15 * hi)
    if title:
        fig.suptitle(title, fontsize=10)
    p = Path(path)
    from drill_env.atomicio import savefig

    savefig(fig, p, dpi=110)
    plt.close(fig)
    return p
