"""Environment configuration: scenarios, reward weights and the full :class:`DrillingEnvConfig` (no gymnasium)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

from drill_env.envs.randomization import DomainRandomization
from drill_env.io import scenario_from_log as _from_log  # noqa: F401 (registers Scenario.from_log)
from drill_env.io import scenario_toml as _from_toml  # noqa: F401 (registers Scenario.from_toml)
from drill_env.params import DrillString, LumpedModel, paper_table2, reference_rgd_string
from drill_env.params._validate import check_range, non_negative, positive
from drill_env.params.geometry import physics_d5_string
from drill_env.physics.distributed_params import DistributedConfig, j_well_trajectory
from drill_env.physics.formation import Formation
from drill_env.physics.hydraulics import MudRheology
from drill_env.physics.trajectory import Trajectory
from drill_env.physics.wellbore_friction import Wellbore
from drill_env.rig.heave import HeaveParams
from drill_env.rig.params import RigParams
from drill_env.scenario import Scenario
from drill_env.sensing import HOOKLOAD, SensorConfig
from drill_env.sensing.channels import rig_downhole_channels

OBSERVATION_MODES = ("estimated", "measured", "true")
STRING_MODELS = ("lumped", "distributed")
RIG_FEEDBACK_MODES = ("sensed", "true")
TD_SENSED_MAX_PERIOD_S = 0.05  # [s] slower sensor suites leave the top drive on its own encoder


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the named reward terms (each term is reported in ``info`` as ``reward_<name>``).

    reward = rop · ROP_est/rop_scale − vibration · SSI − torque · (T̄_s − T_lim)⁺/T_lim − bounce · f_off
    where SSI is the stick-slip severity (ω_max − ω_min)/(2 ω_mean) of the bit over the control period (capped at
    ``ssi_cap``) and f_off the fraction of the period the bit was out of contact while drilling.
    """

    rop: float = 1.0  # [-] weight of estimated ROP / rop_scale
    rop_scale_m_per_h: float = 50.0  # [m/h]
    vibration: float = 0.3  # [-] per unit of stick-slip severity
    torque: float = 2.0  # [-] per unit of relative torque excess
    bounce: float = 1.0  # [-] per unit of off-contact fraction
    ssi_cap: float = 3.0  # [-]

    def __post_init__(self) -> None:
        o = type(self).__name__
        for name in ("rop", "vibration", "torque", "bounce"):
            non_negative(o, name, getattr(self, name))
        positive(o, "rop_scale_m_per_h", self.rop_scale_m_per_h, "m/h")
        positive(o, "ssi_cap", self.ssi_cap)


@dataclass(frozen=True)
class CostLimits:
    """Thresholds of the constraint channel ``info["cost"]`` (the safety-gymnasium convention: a per-step cost
    beside the reward, for constrained RL; Gymnasium's 5-tuple is unchanged).

    cost = cost_stick_slip + cost_torque + cost_off_bottom, each an indicator of the step:
    stick-slip severity above ``stick_slip_index``; mean surface torque above the rig's torque limit; the bit
    out of contact more than ``off_bottom_fraction`` of a drilling step (bounce or lost bottom).
    """

    stick_slip_index: float = 1.0  # [-] SSI (ω_max − ω_min)/(2 ω̄) above which the step costs 1
    off_bottom_fraction: float = 0.5  # [-]

    def __post_init__(self) -> None:
        o = type(self).__name__
        positive(o, "stick_slip_index", self.stick_slip_index)
        check_range(o, "off_bottom_fraction", self.off_bottom_fraction, 0.0, 1.0, lo_open=True)


@dataclass(frozen=True)
class DrillingEconomics:
    """What a rig pays, for ``reward_mode="cost_per_metre"`` (docs/envs.md, "The economic objective").

    An episode is one bit run (Bourgoyne et al., *Applied Drilling Engineering*, 1986, eq. 1.16). Its cost so far,
    at time t with m metres drilled and the wear flat grown by Δw from its value at reset:

        C(t) = R · (t + n_stall · t_free + s(t) · t_trip) + C_bit · Δw / w_max

    with R the rig rate [USD/s]; t_free the rig time to pick up and free the string after a torque trip (a stall,
    n_stall ∈ {0, 1}); t_trip = 2 · bit depth / trip speed the run's round trip, accrued with time while the
    episode runs (s = t / duration) and charged whole (s = 1) when it ends, whatever ends it — a worn-out bit, a
    stall or truncation with the bit in the hole all pay the same trip; C_bit the bit's price, charged by the wear
    the run took over the bit's life 0 … w_max. Every second is rig time, on or off bottom (connections, bounce).
    The objective is the cost per metre Φ(t) = C(t) / max(m, ``min_footage_m``); a step's reward is
    −(Φ(t) − Φ(t − Δt)) / ``cost_scale_usd_per_m`` (Φ(0) = 0), so an episode's return is exactly −Φ(T) / scale:
    per-step and terminal terms on one scale. Defaults: a land rig at 40,000 USD/day, a 15,000 USD PDC bit,
    tripping at 300 m/h, an hour to free a stalled string.
    """

    rig_day_rate_usd: float = 40_000.0  # [USD/day]
    bit_cost_usd: float = 15_000.0  # [USD]
    trip_speed_m_per_h: float = 300.0  # [m/h]
    cost_scale_usd_per_m: float = 100.0  # [USD/m] the return is −Φ(T) / scale
    stall_recovery_h: float = (
        1.0  # [h] rig time to pick up off bottom, free the string and resume after a stall
    )
    min_footage_m: float = 1.0  # [m] Φ divides by at least this footage (an idle bit is not free)

    def __post_init__(self) -> None:
        o = type(self).__name__
        non_negative(o, "rig_day_rate_usd", self.rig_day_rate_usd, "USD/day")
        non_negative(o, "bit_cost_usd", self.bit_cost_usd, "USD")
        check_range(o, "trip_speed_m_per_h", self.trip_speed_m_per_h, 1.0, 5000.0, unit="m/h")
        positive(o, "cost_scale_usd_per_m", self.cost_scale_usd_per_m, "USD/m")
        check_range(o, "stall_recovery_h", self.stall_recovery_h, 0.0, 240.0, unit="h")
        check_range(o, "min_footage_m", self.min_footage_m, 0.01, 100.0, unit="m")


REWARD_MODES = ("rop", "cost_per_metre")


SCENARIOS: dict[str, Scenario] = {
    "default": Scenario(),
    "random": Scenario(name="random", formation=None, randomize=True),
    "connections": Scenario(name="connections", connection_interval_s=600.0),
    "hard_rock": Scenario(name="hard_rock", formation=Formation.uniform(110e6, 0.65)),
    "soft_rock": Scenario(name="soft_rock", formation=Formation.uniform(30e6, 0.55)),
    # scenarios where estimation is hard: the default formation with the rig changes of ESTIMATION_PRESETS
    "rig_1hz": Scenario(name="rig_1hz"),
    "heave": Scenario(name="heave"),
    "hookload_drift": Scenario(name="hookload_drift"),
    "telemetry": Scenario(name="telemetry"),
    # the distributed string in a J-well (DEVIATED_PRESET): pumps at 0.03 m³/s (≈ 475 gpm) while drilling
    "deviated": Scenario(name="deviated", pump_rate_m3_per_s=0.03),
}


def _telemetry_sensors() -> SensorConfig:
    """The paper's surface sensors and a mud-pulse downhole sub: a frame every 5 s, 10 s late, 5 % frames lost
    and outages (pumps off, noise) of 30 s on average about every 5 min."""
    sub = rig_downhole_channels(sample_period_s=5.0, delay_s=10.0)
    sub = tuple(replace(c, dropout_prob=0.05, burst_prob_per_s=3e-3, burst_mean_s=30.0) for c in sub)
    return replace(SensorConfig.paper(include_downhole=True), downhole=sub)


# The config fields each estimation scenario sets (DrillingEnvConfig.for_scenario; gym.make(id, scenario=name)):
# * rig_1hz: the rig's sensors logged at 1 Hz, as most rig data is (quantisation, drift, offsets, dropouts);
# * heave: a floater's heave of ±1.5 m at 12 s seen by the block-position sensor, compensated to 10 % with a
#   0.1 rad phase error (drill_env.rig.heave); the bit does not move with it;
# * hookload_drift: hook-load calibration drift (0.5 kN/√s, ~2 t over the episode) and 3 t of deadline-anchor
#   hysteresis, on the paper's sensors;
# * telemetry: a downhole sub over mud-pulse telemetry (late, slow, with gaps) beside the paper's surface sensors.
ESTIMATION_PRESETS: dict[str, dict[str, object]] = {
    "rig_1hz": {"sensors": SensorConfig.rig_1hz()},
    "heave": {"heave": HeaveParams()},
    "hookload_drift": {
        "sensors": SensorConfig.paper().with_channel(HOOKLOAD, drift_std_per_sqrt_s=500.0, hysteresis=30e3)
    },
    "telemetry": {"sensors": _telemetry_sensors()},
}


def deviated_well_string() -> DrillString:
    """The ``deviated`` scenario's string: docs/physics.md §D.5's 5" pipe over 200 m of 6.5" collars, 4,000 m MD in the
    J-well of :func:`~drill_env.physics.distributed_params.j_well_trajectory` (vertical to the kick-off at 800 m,
    3°/30 m build to a 60° tangent held from 1,400 m to TD; TVD at the bit ≈ 2,450 m), bit at TD."""
    return physics_d5_string(3800.0, 200.0, trajectory=j_well_trajectory(4000.0))


def deviated_rig() -> RigParams:
    """The rig of the ``deviated`` scenario: the default rig with the autodriller's gains scaled to the softer
    4 km string (K_a 1.9e5 vs 7.0e5 N/m: the same ≈ 5 s closed-loop time constant) and the driller's torque limit
    raised to 30 kN·m (the make-up torque of 5" NC50), since along-string friction alone takes ≈ 18 kN·m."""
    base = RigParams()
    ad = base.autodriller
    scale = 7.0136e5 / 1.915e5
    ad = replace(
        ad, kp_m_per_s_per_n=ad.kp_m_per_s_per_n * scale, ki_m_per_s2_per_n=ad.ki_m_per_s2_per_n * scale
    )
    return replace(base, autodriller=ad, torque_limit_nm=30e3)


# one object per preset field (DrillString and Trajectory compare by identity of the well path)
_DEVIATED_STRING = deviated_well_string()
DEVIATED_PRESET: dict[str, object] = {
    "string_model": "distributed",
    "string": _DEVIATED_STRING,
    "wellbore": Wellbore(
        casing_shoe_md_m=2000.0
    ),  # 9 5/8" casing (μ 0.20) to 2,000 m MD, 8.5" open hole (μ 0.25)
    "rig": deviated_rig(),
    "wob_correction": True,
}
ESTIMATION_PRESETS["deviated"] = DEVIATED_PRESET
# preset fields a user may change and keep the scenario (an ablation of the WOB correction, another rig or hole)
TUNABLE_PRESET_FIELDS = ("wob_correction", "rig", "wellbore")


def get_scenario(name_or_scenario: str | Scenario) -> Scenario:
    if isinstance(name_or_scenario, Scenario):
        return name_or_scenario
    if name_or_scenario not in SCENARIOS:
        raise ValueError(
            f"scenario must be one of {sorted(SCENARIOS)} or a Scenario, got {name_or_scenario!r}"
        )
    return SCENARIOS[name_or_scenario]


@dataclass(frozen=True)
class DrillingEnvConfig:
    """Everything that defines the environment. All fields validated; SI except where the name says otherwise.

    Attributes:
        model: lumped string + bit (paper Table 2, M = 3.4e4 kg; ``BitParams.cutter_exposure_m`` adds a founder point).
        string: geometry for the static elongation (the §A.7 reference string, consistent with Table 2).
        rig: top drive, autodriller, wear, setpoint ranges and limits.
        sensors: sensor suite (default: the paper's 100 Hz white-noise sensors).
        scenario: default scenario (name or :class:`Scenario`).
        rewards: reward weights.
        observation: ``"estimated"`` (KF), ``"measured"`` (raw sensor derivatives) or ``"true"`` (ablation).
        dt_phys_s: physics substep.
        control_period_s: agent step (``env.dt``).
        initial_wob_n, initial_rpm: setpoints at reset (also the static-elongation reference WOB).
        mud_density_kg_per_m3: for buoyancy in the static elongation.
        kf_q, kf_r: KF covariances (diagonals); ``None`` = the paper's Q and R (Q scaled by Δt / 0.01 s at a
            sensor rate other than the paper's 100 Hz, so its per-second intensity is kept; R per sample).
        rig_feedback: ``"sensed"`` (default): the autodriller holds WOB from the sensed hook load, its weight
            indicator tared from the sensed off-bottom hook load (at reset, and again while the string hangs in
            slips at each connection), and the top-drive loop acts on the sensed speed (when the sensors sample at
            ≥ 20 Hz; a slower suite is a data logger, not what a drive's speed loop reads, so the drive keeps its
            own encoder); ``"true"``: both act on the true values (ablation).
        heave: vessel heave of a floating rig (:class:`~drill_env.rig.heave.HeaveParams`); None: a fixed rig.
        reward_mode: ``"rop"`` (default: estimated ROP and the penalty terms) or ``"cost_per_metre"`` (the
            economic objective of :class:`DrillingEconomics` alone: ``reward_cost_per_metre`` = −ΔΦ / scale each
            step, so the return is −Φ(T) / scale; the other terms are 0, what they stand for priced in Φ).
        economics: rig rate, bit cost, trip speed, stall recovery for ``reward_mode="cost_per_metre"``.
        costs: thresholds of the constraint channel ``info["cost"]``.
        estimator: the observer in the loop: ``"kf_paper"`` (the compiled paper's KF, uses ``kf_q``/``kf_r``), any
            causal name of ``drill_env.estimation.observers.OBSERVERS``, an observer object (copied per env) or a
            zero-argument factory (:mod:`drill_env.envs.estimator`).
        string_model: ``"lumped"`` (default: the paper's single segment ``model`` in a vertical hole) or
            ``"distributed"``: the axial–torsional chain of docs/physics.md §D built from ``string`` (waves, along-string
            Coulomb friction with stick, mud damping, the hydraulic force of eq. 6), with the same bit–rock law; the
            estimator keeps the paper's lumped depth model (eq. 22 with K_a of ``lumped_from_geometry(string)``),
            so it now carries a real model error against the string's integrated strain.
        trajectory: the well path of the distributed string (a :class:`~drill_env.physics.trajectory.Trajectory`);
            ``None``: ``string.trajectory`` (vertical when that is ``None``). Lumped: must be ``None``.
        distributed: discretisation and damping of the distributed string (element length, BHA, normal force).
        wellbore: casing shoe, hole sizes and friction factors per open/cased section (distributed string).
        rheology: mud rheology of the hydraulic force (distributed string; the pump rate is the scenario's).
        wob_correction: the autodriller holds WOB through the paper's WOB-from-hook-load correction (§2.1, eqs.
            3–9: torque & drag of ``string`` in its well, with the hydraulic force at the current pump rate) instead
            of the naive off-bottom minus on-bottom hook load (weight indicator tared rotating off bottom with the
            pumps on, :mod:`drill_env.envs.wob`). In a vertical drag-free string the two agree.
        randomization: what every reset draws (:class:`~drill_env.envs.randomization.DomainRandomization`);
            ``None``: the scenario's (``DomainRandomization()`` for a scenario with ``randomize=True``, else
            nothing).
    """

    model: LumpedModel = field(default_factory=paper_table2)
    string: DrillString = field(default_factory=reference_rgd_string)
    rig: RigParams = field(default_factory=RigParams)
    sensors: SensorConfig = field(default_factory=SensorConfig.paper)
    scenario: str | Scenario = "default"
    rewards: RewardWeights = field(default_factory=RewardWeights)
    observation: str = "estimated"
    dt_phys_s: float = 2e-3  # [s] (episode statistics converge: see README, "Time step")
    control_period_s: float = 1.0  # [s]
    initial_wob_n: float = 40e3  # [N]
    initial_rpm: float = 100.0  # [rpm]
    mud_density_kg_per_m3: float = 1200.0  # [kg/m³]
    kf_q: tuple[float, float, float, float] | None = None
    kf_r: tuple[float, float] | None = None
    estimator: Any = "kf_paper"
    rig_feedback: str = "sensed"
    heave: HeaveParams | None = None
    reward_mode: str = "rop"
    economics: DrillingEconomics = field(default_factory=DrillingEconomics)
    costs: CostLimits = field(default_factory=CostLimits)
    string_model: str = "lumped"
    trajectory: Any = None  # Trajectory | None
    distributed: DistributedConfig = field(default_factory=DistributedConfig)
    wellbore: Wellbore = field(default_factory=Wellbore)
    rheology: MudRheology = field(default_factory=MudRheology)
    wob_correction: bool = False
    randomization: DomainRandomization | None = None

    def __post_init__(self) -> None:
        o = type(self).__name__
        if self.string_model not in STRING_MODELS:
            raise ValueError(f"{o}.string_model must be one of {STRING_MODELS}, got {self.string_model!r}")
        if self.trajectory is not None:
            if not isinstance(self.trajectory, Trajectory):
                raise ValueError(
                    f"{o}.trajectory must be a Trajectory or None, got {type(self.trajectory).__name__}"
                )
            if self.string_model != "distributed":
                raise ValueError(
                    f"{o}.trajectory needs string_model='distributed' (the lumped hole is vertical)"
                )
            if self.trajectory.td_m < self.string.bit_depth_md_m - 1e-6:
                raise ValueError(
                    f"{o}.trajectory must reach the bit: TD {self.trajectory.td_m:g} m < bit MD "
                    f"{self.string.bit_depth_md_m:g} m of string"
                )
        for name, cls in (
            ("distributed", DistributedConfig),
            ("wellbore", Wellbore),
            ("rheology", MudRheology),
        ):
            if not isinstance(getattr(self, name), cls):
                raise ValueError(
                    f"{o}.{name} must be a {cls.__name__}, got {type(getattr(self, name)).__name__}"
                )
        if not isinstance(self.wob_correction, bool):
            raise ValueError(f"{o}.wob_correction must be True or False, got {self.wob_correction!r}")
        if self.observation not in OBSERVATION_MODES:
            raise ValueError(f"{o}.observation must be one of {OBSERVATION_MODES}, got {self.observation!r}")
        get_scenario(self.scenario)
        check_range(o, "dt_phys_s", self.dt_phys_s, 1e-5, 2e-3, unit="s")
        check_range(o, "control_period_s", self.control_period_s, 0.01, 60.0, unit="s")
        ratio = self.control_period_s / self.sensors.sample_period_s
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError(
                f"{o}.control_period_s must be a whole multiple of the sensor period "
                f"{self.sensors.sample_period_s:g} s, got {self.control_period_s!r}"
            )
        sub = self.sensors.sample_period_s / self.dt_phys_s
        if abs(sub - round(sub)) > 1e-6 or round(sub) < 1:
            raise ValueError(
                f"{o}.dt_phys_s must divide the sensor period {self.sensors.sample_period_s:g} s, got {self.dt_phys_s!r}"
            )
        lo, hi = self.rig.wob_range_n
        check_range(o, "initial_wob_n", self.initial_wob_n, lo, hi, unit="N")
        lo, hi = self.rig.rpm_range
        check_range(o, "initial_rpm", self.initial_rpm, lo, hi, unit="rpm")
        check_range(o, "mud_density_kg_per_m3", self.mud_density_kg_per_m3, 500.0, 3000.0, unit="kg/m³")
        if self.kf_q is not None and (
            len(self.kf_q) != 4 or any(not (math.isfinite(q) and q >= 0) for q in self.kf_q)
        ):
            raise ValueError(f"{o}.kf_q must be 4 finite values >= 0 (the diagonal of Q), got {self.kf_q!r}")
        if self.kf_r is not None and (
            len(self.kf_r) != 2 or any(not (math.isfinite(r) and r > 0) for r in self.kf_r)
        ):
            raise ValueError(f"{o}.kf_r must be 2 finite values > 0 (the diagonal of R), got {self.kf_r!r}")
        if self.reward_mode not in REWARD_MODES:
            raise ValueError(f"{o}.reward_mode must be one of {REWARD_MODES}, got {self.reward_mode!r}")
        if self.rig_feedback not in RIG_FEEDBACK_MODES:
            raise ValueError(
                f"{o}.rig_feedback must be one of {RIG_FEEDBACK_MODES}, got {self.rig_feedback!r}"
            )
        from drill_env.envs.estimator import check_estimator

        check_estimator(self.estimator, o)
        self._check_randomization(o)

    def _check_randomization(self, o: str) -> None:
        dr = self.randomization
        if dr is None:
            return
        if not isinstance(dr, DomainRandomization):
            raise ValueError(
                f"{o}.randomization must be a DomainRandomization or None, got {type(dr).__name__}"
            )
        need = dr.needs_distributed_string
        if need and self.string_model != "distributed":
            raise ValueError(f"{o}.randomization: {', '.join(need)} need string_model='distributed'")

    @property
    def well_string(self) -> DrillString:
        """``string`` in its well: with ``trajectory`` when one is given (the distributed string's geometry)."""
        if self.trajectory is None:
            return self.string
        return replace(self.string, trajectory=self.trajectory)

    @property
    def samples_per_step(self) -> int:
        return round(self.control_period_s / self.sensors.sample_period_s)

    @property
    def substeps_per_sample(self) -> int:
        return round(self.sensors.sample_period_s / self.dt_phys_s)

    def with_(self, **changes: object) -> DrillingEnvConfig:
        return replace(self, **changes)  # type: ignore[arg-type]

    @classmethod
    def for_scenario(cls, name: str, **changes: object) -> DrillingEnvConfig:
        """The config of a named scenario: ``scenario=name`` plus the rig changes an estimation scenario needs
        (:data:`ESTIMATION_PRESETS`); ``changes`` override them."""
        get_scenario(name)
        return cls(**{"scenario": name, **ESTIMATION_PRESETS.get(name, {}), **changes})  # type: ignore[arg-type]

    def check_scenario(self, scenario: str | Scenario) -> None:
        """Raise if ``scenario`` is an estimation scenario whose rig changes this config lacks (they are fixed
        when the env is built: create it with that scenario instead of switching at reset)."""
        name = scenario.name if isinstance(scenario, Scenario) else scenario
        for field_name, value in ESTIMATION_PRESETS.get(name, {}).items():
            if field_name in TUNABLE_PRESET_FIELDS:  # a preset's default, not what makes the scenario
                continue
            if getattr(self, field_name) != value:
                raise ValueError(
                    f"scenario {name!r} needs DrillingEnvConfig.{field_name} = its preset; create the env with "
                    f"scenario={name!r} (gym.make(id, scenario={name!r}) or DrillingEnvConfig.for_scenario) "
                    "instead of switching to it at reset"
                )
