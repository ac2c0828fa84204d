"""Named benchmark scenarios, each reproducible from a seed: simulated truth plus the observers' measurements.

The truth is the Table 2 lumped string (M = 3.4e4 kg) integrated at 1e-3 s and sampled at 0.01 s, driven by a
rig programme (block speed, top-drive speed) and a formation (ε by depth), as in
:mod:`drill_env.reproduce.case2`. Depth bookkeeping is the paper's, through :mod:`drill_env.physics.depth`: the
true y1 = MD̃ = MD_measured − MD_initial (eq. 35: block travel, the static elongation exact) = Δz_bit − ΔL_dyn,
y2 = ΔL_dyn (eq. 22: the lumped spring-deflection fluctuation about its reference, as in case 2). "True ROP" is
the bit's axial velocity averaged over a centred 1 s window (as in case 2), Δz_bit the true bit-depth change.
The sensors (:mod:`drill_env.observer_bench.sensors`) go through :mod:`drill_env.sensing`: on the two inputs, or
on the raw rig channels from which y is derived as in the env.

Every draw comes from ``numpy.random.default_rng(SeedSequence([seed, index]))`` spawned into a programme
stream and a sensor stream, so a (scenario, seed) pair is one fixed data set and the sensor noise of one
scenario does not depend on the others. Programme times are fractions of the duration, so ``--quick`` (shorter
runs) keeps every event. Durations (full / quick) are in :data:`SCENARIOS`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from drill_env.estimation.spec import SensorSpec, empty_measurements
from drill_env.observer_bench import sensors
from drill_env.params import paper_table2
from drill_env.physics.depth import dynamic_elongation_lumped, md_tilde
from drill_env.physics.formation import Formation
from drill_env.physics.lumped import SCHEDULE_DTYPE, LumpedState, pack_params, run_schedule, set_steady_state
from drill_env.physics.lumped_state import hookload_n, string_torque_nm
from drill_env.reproduce.case2 import centred_mean
from drill_env.sensing import SensorConfig
from drill_env.units import M_PER_H

__all__ = ["SCENARIOS", "Scenario", "ScenarioData", "scenario_names", "simulate_scenario"]

SAMPLE_S = 0.01  # [s] base sample period of the truth (the paper's 100 Hz)
DT_PHYS_S = 1e-3  # [s] converged physics step
RAMP_S = 2.0  # [s] rig set-point changes are linear ramps of this length


@dataclass(frozen=True)
class Programme:
    """Rig programme and formation of one run: arrays on the 0.01 s grid, or a depth-layered formation."""

    v_top: np.ndarray  # [m/s] block (top) speed
    om_top: np.ndarray  # [rad/s] top-drive speed
    eps: np.ndarray | None = None  # [Pa] ε by time, or None to use ``formation`` by depth
    formation: Formation | None = None
    phase: np.ndarray | None = None  # [-] 1 while the programme drills on bottom, 0 otherwise


@dataclass(frozen=True)
class Scenario:
    """A named scenario: programme builder, sensors (a SensorConfig for the run's duration, see
    :mod:`~drill_env.observer_bench.sensors`), observer rate, durations."""

    name: str
    description: str
    programme: Callable[[np.random.Generator, np.ndarray], Programme]
    sensors: Callable[[float], SensorConfig]
    duration_s: float  # [s] full benchmark
    quick_duration_s: float  # [s] --quick
    sample_s: float = SAMPLE_S  # [s] observer / data rate
    settle_s: float = 10.0  # [s] scores start after this


@dataclass
class ScenarioData:
    """One simulated run as the observers see it (at ``dt_s``) with the truth to score against."""

    name: str
    seed: int
    dt_s: float
    t: np.ndarray  # (T,) [s] sample times
    y: np.ndarray  # (T, 2) [m] measurements [MD̃, ΔL_dyn], NaN = missing
    rop_true: np.ndarray  # (T,) [m/s] 1 s centred mean of the bit velocity
    dz_true: np.ndarray  # (T,) [m] true bit-depth change Δz_bit
    dl_true: np.ndarray  # (T,) [m] true ΔL_dyn
    on_bottom: np.ndarray  # (T,) bool, programme phase drilling
    settle_s: float
    meta: dict = field(default_factory=dict)
    meas: np.ndarray | None = None  # (T,) measurement records (drill_env.estimation.spec), NaN where absent

    @property
    def spec(self) -> SensorSpec:
        """What the observers are bound to: the run's sample period, the fields it fills, Table 2's bit radius
        and compliances."""
        p = paper_table2()
        return SensorSpec(
            dt_s=self.dt_s, channels=sensors.BENCH_FIELDS, bit_radius_m=p.bit.radius_m,
            axial_compliance_m_per_n=1.0 / p.string.axial_stiffness_n_per_m,
            torsional_compliance_rad_per_nm=1.0 / p.string.torsional_stiffness_nm_per_rad, source="benchmark",
        )  # fmt: skip

    def measurements(self) -> np.ndarray:
        """The measurement records (T,) (all NaN for data built without them)."""
        return self.meas if self.meas is not None else empty_measurements(self.t.shape[0])

    @property
    def scored(self) -> np.ndarray:
        """Mask of the samples that are scored (after the settling time)."""
        return self.t >= self.settle_s


# ------------------------------------------------------------------------------------------------ programmes


def _ramp(a: np.ndarray) -> np.ndarray:
    """Causal moving average over RAMP_S: steps become linear ramps."""
    n = round(RAMP_S / SAMPLE_S)
    c = np.concatenate((np.full(n - 1, a[0]), a))
    cs = np.concatenate(([0.0], np.cumsum(c)))
    return (cs[n:] - cs[:-n]) / n


def _steps(t: np.ndarray, fractions: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Piecewise-constant value: values[k] from fraction[k] · duration (fractions[0] = 0)."""
    T = t[-1]
    k = np.searchsorted(fractions * T, t, side="right") - 1
    return np.asarray(values)[np.clip(k, 0, len(values) - 1)]


def _steady(rng: np.random.Generator, t: np.ndarray) -> Programme:
    """Uniform rock, constant RPM; the block speed hunts ±10 % about its set point (period 40–80 s)."""
    v = rng.uniform(20.0, 30.0) / M_PER_H
    period = rng.uniform(40.0, 80.0)
    phase = rng.uniform(0.0, 2.0 * np.pi)
    om = rng.uniform(17.0, 20.0)
    eps = rng.uniform(40e6, 70e6)
    n = t.size
    v_top = v * (1.0 + 0.1 * np.sin(2.0 * np.pi * t / period + phase))
    return Programme(v_top, np.full(n, om), np.full(n, eps), phase=np.ones(n))


def _formation(rng: np.random.Generator, t: np.ndarray) -> Programme:
    k = 4
    fr = np.concatenate(([0.0], np.sort(rng.uniform(0.1, 0.9, k - 1))))
    v = _ramp(_steps(t, fr, rng.uniform(15.0, 40.0, k) / M_PER_H))
    om = _ramp(_steps(t, fr, rng.uniform(17.0, 20.0, k)))
    length = max(float(np.sum(v) * SAMPLE_S), 0.5)
    form = Formation.random(rng, length_m=length, n_layers=(3, 6), rock_energy_pa=(20e6, 90e6))
    return Programme(v, om, None, form, phase=np.ones(t.size))


def _constant(
    v_m_per_h: tuple[float, float], om_rad_per_s: tuple[float, float], eps_pa: tuple[float, float]
) -> Callable[[np.random.Generator, np.ndarray], Programme]:
    """Programme of constant block speed, top-drive speed and rock, each drawn uniformly from its range."""

    def build(rng: np.random.Generator, t: np.ndarray) -> Programme:
        v = rng.uniform(*v_m_per_h) / M_PER_H
        om = rng.uniform(*om_rad_per_s)
        eps = rng.uniform(*eps_pa)
        n = t.size
        return Programme(np.full(n, v), np.full(n, om), np.full(n, eps), phase=np.ones(n))

    return build


_stick_slip = _constant((20.0, 30.0), (4.0, 5.0), (60e6, 80e6))
_bit_bounce = _constant((25.0, 35.0), (12.0, 13.0), (100e6, 110e6))


def _tripping(rng: np.random.Generator, t: np.ndarray) -> Programme:
    """Drill, pick up, trip out and in (top drive stopped), slack off, drill, connection in slips, drill."""
    rop = rng.uniform(20.0, 35.0) / M_PER_H
    om = rng.uniform(17.0, 20.0)
    trip = rng.uniform(0.15, 0.3)  # [m/s] tripping speed
    # (start fraction, block speed, top-drive speed, on bottom)
    prog = (
        (0.00, rop, om, 1),
        (0.22, -0.05, om, 0),  # pick up off bottom
        (0.27, -trip, 0.0, 0),  # trip out
        (0.42, trip, 0.0, 0),  # trip in
        (0.57, 0.05, om, 0),  # slack off to bottom
        (0.62, rop, om, 1),  # drilling
        (0.78, -0.05, om, 0),  # pick up for the connection
        (0.81, 0.0, 0.0, 0),  # in slips: no motion, no rotation
        (0.88, 0.05, om, 0),  # slack off
        (0.91, rop, om, 1),  # drilling
    )
    fr = np.array([p[0] for p in prog])
    v = _steps(t, fr, np.array([p[1] for p in prog]))
    w = _steps(t, fr, np.array([p[2] for p in prog]))
    ph = _steps(t, fr, np.array([p[3] for p in prog], dtype=float))
    eps = np.full(t.size, rng.uniform(40e6, 70e6))
    return Programme(v, w, eps, phase=ph)


SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario(
            "steady",
            "steady drilling: uniform rock, block speed ±10 % about 20–30 m/h",
            _steady,
            sensors.paper_inputs,
            600.0,
            60.0,
        ),
        Scenario(
            "formation_changes",
            "3–6 layers of 20–90 MPa, block-speed steps 15–40 m/h",
            _formation,
            sensors.paper_inputs,
            600.0,
            60.0,
        ),
        Scenario(
            "stick_slip",
            "low RPM (4–5 rad/s), hard rock: torsional stick-slip",
            _stick_slip,
            sensors.paper_inputs,
            600.0,
            60.0,
        ),
        Scenario(
            "bit_bounce",
            "12–13 rad/s, 100–110 MPa: axial vibration, bit off bottom",
            _bit_bounce,
            sensors.paper_inputs,
            600.0,
            60.0,
        ),
        Scenario(
            "tripping",
            "off-bottom pick-up, trip out/in, slack off, connection in slips",
            _tripping,
            sensors.paper_inputs,
            600.0,
            90.0,
        ),
        Scenario(
            "heavy_noise",
            "formation changes with 5× the paper's noise",
            _formation,
            sensors.heavy_noise_inputs,
            600.0,
            60.0,
        ),
        Scenario(
            "hold_dropouts",
            "formation changes; 3 mm depth quantum, 30 % held, 5 % lost samples, feed outages (2 expected per "
            "run, mean 3.5 s)",
            _formation,
            sensors.hold_dropout_inputs,
            600.0,
            60.0,
        ),
        Scenario(
            "rig_1hz",
            "formation changes sampled at 1 Hz (rig data rate)",
            _formation,
            sensors.paper_inputs,  # the 1 Hz decimation is the scenario's sample_s
            3600.0,
            600.0,
            sample_s=1.0,
            settle_s=30.0,
        ),
        Scenario(
            "rig_sensors",
            "formation changes seen through drill_env.sensing's rig suite (block position, hook load: noise, "
            "calibration bias, drift, quantisation, hold, dropouts, feed outages); y built as in the env",
            _formation,
            sensors.rig_channels,
            600.0,
            60.0,
        ),
        Scenario(
            "sensor_drift",
            "formation changes; random-walk drift 2 mm/√s on MD̃, 1 mm/√s on ΔL_dyn",
            _formation,
            sensors.drift_inputs,
            600.0,
            60.0,
        ),
    )
}


def scenario_names() -> tuple[str, ...]:
    """Names of :data:`SCENARIOS` in benchmark order."""
    return tuple(SCENARIOS)


# ------------------------------------------------------------------------------------------------ simulation


def _physics(prog: Programme, n: int) -> dict[str, Any]:
    """Integrate the lumped string through the programme; returns truth arrays on the 0.01 s grid."""
    row = pack_params(paper_table2())
    substeps = round(SAMPLE_S / DT_PHYS_S)
    st = LumpedState.zeros(1)
    if prog.eps is not None:
        eps0 = float(prog.eps[0])
    else:
        assert prog.formation is not None  # a programme has either ε by time or a formation
        eps0 = float(prog.formation.rock_energy_at(0.0))
    ss = set_steady_state(
        st, 0, row, top_speed_m_per_s=float(prog.v_top[0]), rotary_speed_rad_per_s=float(prog.om_top[0]),
        rock_energy_pa=eps0,
    )  # fmt: skip
    x0 = float(st.rec["x"][0])
    u_top0 = float(st.rec["u_top"][0])  # block position at the start: MD_initial of eq. (35)
    rec = np.empty(n, SCHEDULE_DTYPE)
    chunk = 100 if prog.eps is None else 5000
    eps_used = np.empty(n)
    for a in range(0, n, chunk):
        idx = slice(a, min(a + chunk, n))
        if prog.eps is None:
            assert prog.formation is not None
            eps = np.full(
                idx.stop - idx.start, float(prog.formation.rock_energy_at(float(st.rec["x"][0]) - x0))
            )
        else:
            eps = prog.eps[idx]
        eps_used[idx] = eps
        rec[idx] = run_schedule(
            st, 0, row, rock_energy_pa=eps, top_speed_m_per_s=prog.v_top[idx],
            rotary_speed_rad_per_s=prog.om_top[idx], dt_s=DT_PHYS_S, substeps=substeps,
        )  # fmt: skip
    x, u_top = rec["x"], rec["u_top"]
    ws, ka, ca, kt, ct = (float(row[k]) for k in ("ws", "ka", "ca", "kt", "ct"))
    dl = dynamic_elongation_lumped(x, u_top, ws, ss["wob_n"], ka)  # ΔL_dyn (case 2)
    dz = x - x0
    v_top = prog.v_top[:n]
    hookload = hookload_n(ka, ca, x, u_top, rec["v"], v_top)
    torque = string_torque_nm(kt, ct, rec["theta_top"], rec["phi"], prog.om_top[:n], rec["omega"])
    return {
        "raw": np.stack([u_top, hookload, torque, prog.om_top[:n]], axis=1),  # sensing's surface channels
        # eq. (35) from block travel; eq. (22) from the hook load zeroed off bottom (HL = W_s), W_ref = W0
        "reference": sensors.DepthReference(u_top0, ws, ss["wob_n"], 1.0 / ka),
        "y": np.stack([md_tilde(u_top, u_top0, 0.0), dl], axis=1),  # true [MD̃, ΔL_dyn]
        "dz": dz,
        "dl": dl,
        "rop": centred_mean(rec["v_mean"], round(1.0 / SAMPLE_S)),
        "eps": eps_used,
        "omega": rec["omega"],
        "wob": rec["wob"],
    }


def simulate_scenario(
    name: str, seed: int = 0, *, quick: bool = False, duration_s: float | None = None
) -> ScenarioData:
    """Simulate scenario ``name`` for ``seed``; the duration is the scenario's (``quick``: its quick one).

    Raises:
        ValueError: for an unknown name, a negative seed or a duration outside [20 s, 1e5 s].
    """
    if name not in SCENARIOS:
        raise ValueError(f"scenario name must be one of {scenario_names()}, got {name!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    sc = SCENARIOS[name]
    dur = (sc.quick_duration_s if quick else sc.duration_s) if duration_s is None else float(duration_s)
    if not 20.0 <= dur <= 1e5:
        raise ValueError(f"duration_s must be in [20, 1e5] s, got {duration_s!r}")
    index = scenario_names().index(name)
    # a third stream for the torque and speed sensors: the first two (and so y) are those of spawn(2)
    prog_rng, sens_rng, meas_rng = (
        np.random.default_rng(s) for s in np.random.SeedSequence([int(seed), index]).spawn(3)
    )
    n = round(dur / SAMPLE_S)
    t = np.arange(1, n + 1) * SAMPLE_S
    prog = sc.programme(prog_rng, t)
    truth = _physics(prog, n)
    y, raw_sensed = sensors.measure(
        sc.sensors(dur), sens_rng, y_true=truth["y"], raw_true=truth["raw"], reference=truth["reference"]
    )
    k = max(1, round(sc.sample_s / SAMPLE_S))
    sl = slice(k - 1, None, k)
    meas = sensors.measurements(t, sc.sample_s, y, raw_sensed, truth["raw"], truth["reference"], meas_rng)
    phase = prog.phase if prog.phase is not None else np.ones(n)
    return ScenarioData(
        name=name,
        seed=int(seed),
        dt_s=sc.sample_s,
        t=t[sl].copy(),
        y=y[sl].copy() if k > 1 else y,
        rop_true=truth["rop"][sl].copy(),
        dz_true=truth["dz"][sl].copy(),
        dl_true=truth["dl"][sl].copy(),
        on_bottom=phase[sl] > 0.5,
        settle_s=sc.settle_s,
        meas=meas[sl].copy(),
        meta={
            "duration_s": dur,
            "description": sc.description,
            "stick_fraction": float(np.mean(truth["omega"] <= 1e-6)),
            "off_bottom_fraction": float(np.mean(truth["wob"] <= 0.0)),
            "eps_mean_mpa": float(np.mean(truth["eps"]) / 1e6),
        },
    )
