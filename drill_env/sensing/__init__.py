"""Rig-like sensing over batches of environments (no gymnasium here).

* :class:`ChannelSpec` — error model of one channel (noise, bias, drift, quantisation, dropouts, bursts,
  sample-and-hold, telemetry delay, slow reading period, clip); standard channel names and default numbers in
  :mod:`drill_env.sensing.channels`.
* :class:`SensorConfig` — base rate, channels, global noise scale, presets :meth:`SensorConfig.paper` (100 Hz,
  the paper's R), :meth:`SensorConfig.rig`, :meth:`SensorConfig.rig_1hz`, :meth:`SensorConfig.noiseless`.
* :class:`SensorBank` — state and the vectorised ``sense(true (B, S, C)) -> measured (B, S, C)``;
  :func:`sense_record` — one whole record of one env, (T, C) → (T, C), through a bank of one.
"""

from drill_env.sensing.channels import (
    BIT_SPEED_DOWNHOLE,
    BLOCK_POSITION,
    DOWNHOLE_CHANNEL_NAMES,
    HOOKLOAD,
    PAPER_AXIAL_STIFFNESS_N_PER_M,
    PAPER_R_DIAG,
    SURFACE_CHANNEL_NAMES,
    SURFACE_TORQUE,
    TOB_DOWNHOLE,
    TOPDRIVE_SPEED,
    WOB_DOWNHOLE,
    ChannelSpec,
    hookload_std_for_elongation,
    ideal_channels,
    paper_downhole_channels,
    paper_surface_channels,
    rig_downhole_channels,
    rig_surface_channels,
)
from drill_env.sensing.config import SensorConfig
from drill_env.sensing.suite import SensorBank, sense_record

__all__ = [
    "BIT_SPEED_DOWNHOLE",
    "BLOCK_POSITION",
    "DOWNHOLE_CHANNEL_NAMES",
    "HOOKLOAD",
    "PAPER_AXIAL_STIFFNESS_N_PER_M",
    "PAPER_R_DIAG",
    "SURFACE_CHANNEL_NAMES",
    "SURFACE_TORQUE",
    "TOB_DOWNHOLE",
    "TOPDRIVE_SPEED",
    "WOB_DOWNHOLE",
    "ChannelSpec",
    "SensorBank",
    "SensorConfig",
    "hookload_std_for_elongation",
    "ideal_channels",
    "paper_downhole_channels",
    "paper_surface_channels",
    "rig_downhole_channels",
    "rig_surface_channels",
    "sense_record",
]
