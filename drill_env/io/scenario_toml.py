"""A scenario as a TOML file, and back: what ``drill-env scenario from-log LOG --out FILE.toml`` writes.

Layout (every number in SI; the file is plain TOML, written by :func:`write_scenario_toml` without a TOML writer
dependency)::

    [scenario]                     # the Scenario fields (all but the formation)
    name = "log:F-9A_time_30s"
    duration_s = 86010.0
    initial_wear_flat_m = 0.0012
    connection_interval_s = 0.0
    connection_duration_s = 90.0

    [[layers]]                     # the formation, top_m from the section start
    top_m = 0.0
    rock_energy_pa = 1.2e8
    friction_mu = 0.6
    name = "log0"

    [source]                       # provenance and the calibration's figures (informative)
    [envelope]                     # the log's WOB [N] and RPM [rpm] on bottom, 5th-95th percentiles
    [schedule]                     # the log's WOB/RPM and ROP per layer (drill_env.envs.log_schedule replays it)
    depth_m = [...]  wob_n = [...]  rpm = [...]  rop_m_per_h = [...]

:func:`load_scenario_toml` returns the :class:`drill_env.envs.config.Scenario` (``Scenario.from_toml``), usable as
``env.reset(options={"scenario": sc})`` and ``gym.make(id, scenario=sc)``; :func:`load_schedule_toml` the
schedule. Unknown keys in ``[scenario]`` or ``[[layers]]`` are refused by name.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.io.inputs import loads_toml
from drill_env.scenario import register_loader

__all__ = ["load_scenario_toml", "load_schedule_toml", "read_scenario_toml", "write_scenario_toml"]

_FIRST_KEYS = ("name", "duration_s", "initial_wear_flat_m", "connection_interval_s", "connection_duration_s")
_LAYER_KEYS = ("top_m", "rock_energy_pa", "friction_mu", "name")
_SCHEDULE_KEYS = ("depth_m", "wob_n", "rpm", "rop_m_per_h")


def _scenario_keys() -> tuple[str, ...]:
    """The Scenario fields a file holds (all but the formation, which is [[layers]]), the usual ones first."""
    from dataclasses import fields

    from drill_env.scenario import Scenario

    names = [f.name for f in fields(Scenario) if f.name != "formation"]
    return tuple([k for k in _FIRST_KEYS if k in names] + [k for k in names if k not in _FIRST_KEYS])


def _val(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if not math.isfinite(f):
            return "nan" if math.isnan(f) else ("inf" if f > 0 else "-inf")
        return repr(f)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)  # a JSON string is a valid TOML basic string
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_val(x) for x in v) + "]"
    if v is None:
        return '""'
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def write_scenario_toml(
    path: str | Path,
    scenario: Any,
    *,
    source: dict[str, Any] | None = None,
    envelope: dict[str, Any] | None = None,
    schedule: dict[str, Any] | None = None,
) -> Path:
    """Write ``scenario`` (a Scenario with a formation) and the optional sections to ``path`` (module docstring)."""
    if scenario.formation is None:
        raise ValueError("write_scenario_toml: the scenario needs a formation (a randomised one has none)")
    lines = [
        "# drill_env scenario (drill-env scenario from-log); load with drill_env.envs.Scenario.from_toml",
        "",
    ]
    lines.append("[scenario]")
    lines += [f"{k} = {_val(getattr(scenario, k))}" for k in _scenario_keys()]
    for sec, body in (("source", source), ("envelope", envelope)):
        if body:
            lines += ["", f"[{sec}]"] + [f"{k} = {_val(v)}" for k, v in body.items()]
    for ly in scenario.formation.layers:
        lines += ["", "[[layers]]"] + [f"{k} = {_val(getattr(ly, k))}" for k in _LAYER_KEYS]
    if schedule:
        lines += ["", "[schedule]"] + [
            f"{k} = {_val(np.asarray(schedule[k]).tolist())}" for k in _SCHEDULE_KEYS
        ]
    p = Path(path)
    p.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return p


MAX_SCENARIO_BYTES = 50_000_000  # a 1 m profile of 20 km with its schedule is a few MB


def read_scenario_toml(path: str | Path) -> dict[str, Any]:
    """The parsed TOML (a UTF-8 BOM is accepted); ValueError naming the file and the line on bad TOML."""
    p = Path(path)
    if p.exists() and not p.is_file():  # a FIFO or a device would block or never end
        raise ValueError(f"scenario file {path}: not a regular file")
    try:
        with open(p, "rb") as fh:
            data = fh.read(MAX_SCENARIO_BYTES + 1)
    except FileNotFoundError:
        raise FileNotFoundError(f"scenario file {path} not found") from None
    except (IsADirectoryError, PermissionError) as exc:
        raise ValueError(f"scenario file {path}: cannot be read ({exc.__class__.__name__})") from None
    if len(data) > MAX_SCENARIO_BYTES:
        raise ValueError(f"scenario file {path}: larger than {MAX_SCENARIO_BYTES} bytes; not a scenario file")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ValueError(f"scenario file {path}: not a UTF-8 text file ({exc.__class__.__name__})") from None
    return loads_toml(text, f"scenario file {path}", "scenario")


def load_scenario_toml(path: str | Path) -> Any:
    """The :class:`drill_env.scenario.Scenario` of a file written by :func:`write_scenario_toml`."""
    from drill_env.physics.formation import Formation, Layer
    from drill_env.scenario import Scenario

    doc = read_scenario_toml(path)
    sc = doc.get("scenario", {})
    if not isinstance(sc, dict):
        raise ValueError(f"scenario file {path}: [scenario] must be a table")
    allowed = _scenario_keys()
    bad = sorted(set(sc) - set(allowed))
    if bad:
        raise ValueError(f"scenario file {path}: unknown [scenario] keys {bad}; allowed: {list(allowed)}")
    layers = doc.get("layers")
    if not isinstance(layers, list) or not layers:
        raise ValueError(f"scenario file {path}: needs at least one [[layers]] table (top_m, rock_energy_pa)")
    out = []
    for j, ly in enumerate(layers):
        if not isinstance(ly, dict):
            raise ValueError(f"scenario file {path}: layers[{j}] must be a table")
        bad = sorted(set(ly) - set(_LAYER_KEYS))
        if bad:
            raise ValueError(
                f"scenario file {path}: layers[{j}]: unknown keys {bad}; allowed: {list(_LAYER_KEYS)}"
            )
        for need in ("top_m", "rock_energy_pa"):
            if not isinstance(ly.get(need), (int, float)) or isinstance(ly.get(need), bool):
                raise ValueError(
                    f"scenario file {path}: layers[{j}].{need} must be a number, got {ly.get(need)!r}"
                )
        try:
            out.append(Layer(**ly))
        except (TypeError, ValueError) as exc:
            raise ValueError(f"scenario file {path}: layers[{j}]: {exc}") from None
    kw = {k: v for k, v in sc.items()}
    try:
        return Scenario(formation=Formation(tuple(out)), **kw)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"scenario file {path}: {exc}") from None


def load_schedule_toml(path: str | Path) -> dict[str, np.ndarray]:
    """The ``[schedule]`` of a scenario file: depth_m, wob_n, rpm, rop_m_per_h arrays of one length."""
    doc = read_scenario_toml(path)
    s = doc.get("schedule")
    if not isinstance(s, dict):
        raise ValueError(
            f"scenario file {path}: has no [schedule] (write it with drill-env scenario from-log)"
        )
    out = {}
    for k in _SCHEDULE_KEYS:
        try:
            out[k] = np.asarray(s[k], dtype=np.float64)
        except (KeyError, TypeError, ValueError):
            raise ValueError(f"scenario file {path}: [schedule].{k} must be a list of numbers") from None
    if len({a.size for a in out.values()}) != 1 or out["depth_m"].size == 0:
        raise ValueError(f"scenario file {path}: the [schedule] lists must be non-empty and of one length")
    return out


register_loader("toml", load_scenario_toml)  # Scenario.from_toml
