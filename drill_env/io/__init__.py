"""Real drilling-log readers (CSV with a TOML mapping, WITSML 1.4.1.1 ``log``, LAS 2.0), units and rig states.

Every reader returns a :class:`DrillingLog`: seconds from the first sample (plus the absolute start time when
known), canonical channels in SI (:data:`CANONICAL_CHANNELS`; rotary speed in rad/s) with NaN where missing, and
a :class:`QualityReport` counting, per channel, null markers, empty cells, text, out-of-range values and
sample-and-hold runs, plus rows with bad, out-of-order or duplicate time and the gaps. Nothing missing is ever
turned into a number.

* :func:`load_log` dispatches on extension/content; :func:`load_csv`, :func:`load_witsml`, :func:`load_las`.
* Mappings: TOML format in :mod:`drill_env.io.mapping`; shipped ones via :func:`list_mappings`
  (``volve_f9a_time_30s``, ``pdc_sample1``, ``volve_f9_witsml``, ``witsml_default``).
* Units through pint (:mod:`drill_env.io.units`, lazy import): :func:`parse_unit`, :func:`conversion_factor`.
* Rig states: :class:`RigState`, :func:`rig_state`, :func:`on_bottom_mask`, :func:`on_bottom_segments`
  (code tables in :mod:`~drill_env.io.rigcodes`, the rule classifier in :mod:`~drill_env.io.rigrules`, partial
  channel sets completed for it by :mod:`~drill_env.io.fallbacks`).
* Observer measurements for replay (:mod:`drill_env.io.measurements`): :func:`measured_depth`,
  :func:`dynamic_elongation` (paper eqs. 35 and 22).
* Untrusted input: unit strings pass an allow-list grammar before pint, every count in a mapping is bounded, XML
  is parsed with defusedxml, the CSV reader streams and keeps only the mapped columns.
* Layout: :mod:`~drill_env.io.timeaxis` (time parsing and repair), :mod:`~drill_env.io.checks` (holds, unit
  mistakes), :mod:`~drill_env.io.report` (:class:`QualityReport`), :mod:`~drill_env.io.mapping_spec` /
  :mod:`~drill_env.io.mapping_parse` (mappings), :mod:`~drill_env.io.scenario_from_log` (ε(depth) from a log).
* CSV output with unit-carrying names: :meth:`DrillingLog.to_columns` (``hookload_N``, ``rpm_rad_per_s``, ...).

pint, lasio and defusedxml are optional: ``uv pip install -e ".[logs]"`` from a clone.
"""

from drill_env.io.csv_reader import load_csv
from drill_env.io.las import load_las
from drill_env.io.loader import DATA_DIR_ENV, load_log, shared_data_dir, sniff_format
from drill_env.io.log import (
    CANONICAL_CHANNELS,
    ChannelQuality,
    DrillingLog,
    Gap,
    LogFormatError,
    MappingError,
    QualityReport,
)
from drill_env.io.mapping import LogMapping, list_mappings, load_mapping, mappings_dir
from drill_env.io.measurements import dynamic_elongation, measured_depth
from drill_env.io.quality import DEFAULT_RANGES_SI, HOLD_CHANNELS, NullSpec, QualityOptions
from drill_env.io.rigstate import (
    RigState,
    RigStateRules,
    Segment,
    classify_by_rules,
    decode_rig_codes,
    decode_volve_activity,
    decode_wits_activity,
    mask_segments,
    on_bottom_mask,
    on_bottom_segments,
    rig_state,
)
from drill_env.io.units import (
    SI_UNITS,
    UNIT_ALIASES,
    conversion_factor,
    parse_unit,
    rad_per_s_to_rpm,
    rpm_to_rad_per_s,
    to_si,
)
from drill_env.io.witsml import load_witsml

__all__ = [
    "CANONICAL_CHANNELS",
    "DATA_DIR_ENV",
    "DEFAULT_RANGES_SI",
    "HOLD_CHANNELS",
    "SI_UNITS",
    "UNIT_ALIASES",
    "ChannelQuality",
    "DrillingLog",
    "Gap",
    "LogFormatError",
    "LogMapping",
    "MappingError",
    "NullSpec",
    "QualityOptions",
    "QualityReport",
    "RigState",
    "RigStateRules",
    "Segment",
    "classify_by_rules",
    "conversion_factor",
    "decode_rig_codes",
    "decode_volve_activity",
    "decode_wits_activity",
    "dynamic_elongation",
    "list_mappings",
    "load_csv",
    "load_las",
    "load_log",
    "load_mapping",
    "load_witsml",
    "mappings_dir",
    "mask_segments",
    "measured_depth",
    "on_bottom_mask",
    "on_bottom_segments",
    "parse_unit",
    "rad_per_s_to_rpm",
    "rig_state",
    "rpm_to_rad_per_s",
    "shared_data_dir",
    "sniff_format",
    "to_si",
]
