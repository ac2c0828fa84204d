"""Sensor errors of the benchmark scenarios, all through :mod:`drill_env.sensing` (its one error model).

A scenario's sensors are a :class:`~drill_env.sensing.SensorConfig` at the 100 Hz truth rate, of one of two
layouts:

* **the observer inputs** (:data:`INPUT_CHANNELS`): the two inputs y = [MD̃, ΔL_dyn] (eqs. 35, 22) are sensed
  as two channels ``md_tilde_m`` and ``dl_dyn_m`` of the sensing error model (noise, random-walk drift,
  quantisation, sample-and-hold, dropouts, whole-feed outages; :mod:`drill_env.sensing.channels`) applied to
  their true values. This isolates one artefact on one input, which is what most scenarios study;
* **the rig's raw channels** (block position, hook load, torque, top-drive speed, as
  :meth:`SensorConfig.rig() <drill_env.sensing.SensorConfig.rig>`): y is derived from the sensed block position
  and hook load as in the env, y1 = MD̃ = MD_measured − MD_initial (eq. 35, no static-elongation error here) and
  y2 = ΔL_dyn from the hook load (eq. 22), both through :mod:`drill_env.physics.depth`.

The builders take the run's duration (feed outages are set per run). All draws come from the generator passed
to :func:`measure`.

Besides y, an observer sees the whole sample (:func:`measurements`, the fields of
:data:`drill_env.estimation.spec.MEASUREMENT_TABLE`): with the rig layout the sensed raw channels themselves; with
the input layout the block position and hook load that give the sensed y (the inverse of eqs. 35 and 22, so they
carry y's errors), with surface torque and top-drive speed sensed with the paper's white noise
(:data:`TORQUE_SPEED_CHANNELS`, from a stream of their own so that y is the same draw as before). The rig's WOB is
W_s − hook load (the lumped string is vertical and drag-free, and the indicator is zeroed on W_s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drill_env.estimation.spec import empty_measurements
from drill_env.physics.depth import dynamic_elongation_hookload_c, md_tilde
from drill_env.sensing import BLOCK_POSITION, HOOKLOAD, PAPER_R_DIAG, ChannelSpec, SensorConfig, sense_record
from drill_env.sensing.channels import paper_surface_channels
from drill_env.units import KN, KNM, RPM

__all__ = [
    "DL_DYN",
    "INPUT_CHANNELS",
    "MD_TILDE",
    "DepthReference",
    "drift_inputs",
    "heavy_noise_inputs",
    "hold_dropout_inputs",
    "input_config",
    "measure",
    "measurements",
    "paper_inputs",
    "rig_channels",
]

MD_TILDE = "md_tilde_m"  # y1 [m]
DL_DYN = "dl_dyn_m"  # y2 [m]
INPUT_CHANNELS = (MD_TILDE, DL_DYN)
SAMPLE_RATE_HZ = 100.0  # [Hz] the truth grid (0.01 s)
PAPER_NOISE_STD_M = (math.sqrt(PAPER_R_DIAG[0]), math.sqrt(PAPER_R_DIAG[1]))  # [m] 1 cm, 3.16 cm (§5.2)
DEPTH_QUANTUM_M = 0.01 * 0.3048  # [m] 0.01 ft, the DSATS log's block-position resolution


def input_config(
    *,
    noise_scale: float = 1.0,
    drift_std_per_sqrt_s: tuple[float, float] = (0.0, 0.0),
    quantum_m: tuple[float, float] = (0.0, 0.0),
    hold_prob: float = 0.0,
    dropout_prob: float = 0.0,
    outages_per_run: float = 0.0,
    outage_mean_s: float = 3.5,
    duration_s: float = 60.0,
) -> SensorConfig:
    """Sensors on the two observer inputs: the paper's white noise (σ² = R, §5.2) times ``noise_scale`` plus
    the given artefacts, per channel (MD̃, ΔL_dyn); feed outages blank both, ``outages_per_run`` expected
    in ``duration_s`` with geometric length of mean ``outage_mean_s``. Drift is an exact per-sample random walk.
    """
    specs = tuple(
        ChannelSpec(
            name,
            "m",
            noise_std=PAPER_NOISE_STD_M[c],
            drift_std_per_sqrt_s=drift_std_per_sqrt_s[c],
            quantum=quantum_m[c],
            hold_prob=hold_prob,
            dropout_prob=dropout_prob,
        )
        for c, name in enumerate(INPUT_CHANNELS)
    )
    return SensorConfig(
        sample_rate_hz=SAMPLE_RATE_HZ,
        surface=specs,
        downhole=(),
        noise_scale=noise_scale,
        logger_gap_prob_per_s=outages_per_run / duration_s,
        logger_gap_mean_s=outage_mean_s if outages_per_run > 0 else 0.0,
        drift_knot_s=1.0 / SAMPLE_RATE_HZ,
    )


def paper_inputs(duration_s: float) -> SensorConfig:
    """The paper's sensor noise on both inputs (R of §5.2), nothing else."""
    return input_config(duration_s=duration_s)


def heavy_noise_inputs(duration_s: float) -> SensorConfig:
    """Five times the paper's noise."""
    return input_config(noise_scale=5.0, duration_s=duration_s)


def hold_dropout_inputs(duration_s: float) -> SensorConfig:
    """0.01 ft depth quantum, 30 % held and 5 % lost readings per channel, two feed outages expected per run."""
    return input_config(
        quantum_m=(DEPTH_QUANTUM_M, 0.0), hold_prob=0.3, dropout_prob=0.05, outages_per_run=2.0,
        duration_s=duration_s,
    )  # fmt: skip


def drift_inputs(duration_s: float) -> SensorConfig:
    """Random-walk drift 2 mm/√s on MD̃ and 1 mm/√s on ΔL_dyn, on top of the paper's noise."""
    return input_config(drift_std_per_sqrt_s=(2e-3, 1e-3), duration_s=duration_s)


def rig_channels(duration_s: float) -> SensorConfig:
    """The env's rig sensor suite on the raw surface channels (:meth:`SensorConfig.rig`)."""
    return SensorConfig.rig()


@dataclass(frozen=True)
class DepthReference:
    """What eqs. (35) and (22) need besides the sensed channels."""

    md_initial_m: float  # [m] block position at the start (MD_initial)
    hookload_ref_n: float  # [N] off-bottom hook load the weight indicator is zeroed on
    wob_ref_n: float  # [N] bit force already in ΔL_static (the start's steady state)
    compliance_m_per_n: float  # [m/N] Σ L/(E A) (1/K_a for the lumped string)

    def hookload_n(self, dl_dyn_m: np.ndarray) -> np.ndarray:
        """The hook load that eq. (22) turns into ``dl_dyn_m`` (its inverse). # [N]"""
        return dl_dyn_m / self.compliance_m_per_n + (self.hookload_ref_n - self.wob_ref_n)

    def inputs(self, block_m: np.ndarray, hookload_n: np.ndarray) -> np.ndarray:
        """y (T, 2) from block position and hook load: MD̃ (eq. 35, ΔL_static = 0) and ΔL_dyn (eq. 22)."""
        y = np.empty((np.shape(block_m)[0], 2))
        y[:, 0] = md_tilde(block_m, self.md_initial_m, 0.0)
        y[:, 1] = dynamic_elongation_hookload_c(
            np.asarray(hookload_n, dtype=np.float64),
            self.hookload_ref_n,
            self.wob_ref_n,
            self.compliance_m_per_n,
        )
        return y


def measure(
    config: SensorConfig,
    rng: np.random.Generator,
    *,
    y_true: np.ndarray,
    raw_true: np.ndarray,
    reference: DepthReference,
) -> tuple[np.ndarray, np.ndarray | None]:
    """The observers' y (T, 2), NaN where missing, through ``config`` (either layout of the module docstring),
    and the sensed raw channels (T, C) of the rig layout (None for the input layout).

    Args:
        config: sensors on :data:`INPUT_CHANNELS`, or a rig suite whose first channels are block position and
            hook load.
        rng: the scenario's sensor generator.
        y_true: (T, 2) true [MD̃, ΔL_dyn] [m].
        raw_true: (T, C) true raw channels in the rig suite's order.
        reference: the depth references of eqs. (35), (22) for the rig layout.

    Raises:
        ValueError: for a configuration of neither layout.
    """
    names = config.channel_names
    if names == INPUT_CHANNELS:
        return sense_record(config, y_true, rng), None
    if names[:2] == (BLOCK_POSITION, HOOKLOAD):
        meas = sense_record(config, raw_true[:, : config.n_channels], rng)
        return reference.inputs(meas[:, 0], meas[:, 1]), meas
    raise ValueError(
        f"sensor config channels must be {INPUT_CHANNELS} or start with {(BLOCK_POSITION, HOOKLOAD)}, got {names}"
    )


#: surface torque and top-drive speed of the input layout: the paper's white noise (σ 50 N·m, 0.05 rad/s)
TORQUE_SPEED_CHANNELS = SensorConfig(
    sample_rate_hz=SAMPLE_RATE_HZ, surface=paper_surface_channels()[2:], downhole=(), drift_knot_s=0.01
)
#: the measurement fields the benchmark fills (no pump rate, no downhole sub)
BENCH_FIELDS = (
    "t_s", "dt_s", "md_m", "dl_dyn_m", "wob_kn", "wob_naive_kn", "block_position_m", "hookload_kn", "torque_knm",
    "rpm",
)  # fmt: skip


def measurements(
    t: np.ndarray,
    dt_s: float,
    y: np.ndarray,
    raw_sensed: np.ndarray | None,
    raw_true: np.ndarray,
    reference: DepthReference,
    rng: np.random.Generator,
) -> np.ndarray:
    """The measurement records (T,) of a run on the truth grid (module docstring): ``raw_sensed`` (T, ≥ 4) of the
    rig layout, else block position and hook load from y and torque and speed sensed here with ``rng``."""
    rec = empty_measurements(t.shape[0])
    rec["t_s"], rec["dt_s"], rec["md_m"], rec["dl_dyn_m"] = t, dt_s, y[:, 0], y[:, 1]
    if raw_sensed is None:
        block = y[:, 0] + reference.md_initial_m  # eq. (35) with ΔL_static = 0, inverted
        hookload = reference.hookload_n(y[:, 1])
        tq_speed = sense_record(TORQUE_SPEED_CHANNELS, raw_true[:, 2:4], rng)
    else:
        block, hookload, tq_speed = raw_sensed[:, 0], raw_sensed[:, 1], raw_sensed[:, 2:4]
    rec["block_position_m"] = block
    rec["hookload_kn"] = hookload / KN
    rec["wob_kn"] = rec["wob_naive_kn"] = (reference.hookload_ref_n - hookload) / KN
    rec["torque_knm"] = tq_speed[:, 0] / KNM
    rec["rpm"] = tq_speed[:, 1] / RPM
    return rec
