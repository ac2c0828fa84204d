"""The settings of a replay: :class:`ReplayOptions`, frozen and validated at construction."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from drill_env.io.measurements import DYN_MODES
from drill_env.io.rigstate import RigStateRules
from drill_env.params._validate import check_range, non_negative, positive

__all__ = ["DYN_MODES", "GATINGS", "MAX_DT_S", "RIG_SOURCES", "ReplayOptions"]

GATINGS = ("segments", "continuous")
RIG_SOURCES = ("auto", "codes", "rules")
#: Longest filter step the observers accept (the paper's model, ``rop_model``). # [s]
MAX_DT_S = 60.0


def _cov(owner: str, name: str, v: Any) -> np.ndarray | None:
    if v is None:
        return None
    try:
        a = np.array(v, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(
            f"{owner}.{name} must be a diagonal (list of numbers) or a matrix, got {v!r}"
        ) from None
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{owner}.{name} must be finite, got {v!r}")
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class ReplayOptions:
    """How a log is replayed (see :mod:`drill_env.replay` for what each choice means).

    Attributes:
        observer: ``"kf"`` (the paper's filter, eqs. 30–47, in one compiled call) or a name of
            :data:`drill_env.estimation.observers.OBSERVERS`.
        rig_source: rig-state source, ``"auto"`` (activity codes when the log has them, else rules),
            ``"codes"`` or ``"rules"``.
        rules: thresholds of the rule-based rig-state classifier and of the slips test; None → defaults.
        dyn_elongation: y2 source, one of :data:`DYN_MODES` (``"auto"``: WOB, else hook load, else 0).
        dyn_ref_window_s: window of the running mean W_ref in eq. 22. # [s]
        ea_n: E·A of the string; None → 5" × 4.25" drill pipe. # [N]
        dl_static_m: constant static elongation added to MD (eqs. 23–24, 35). # [m]
        gating: ``"segments"`` (restart per on-bottom segment) or ``"continuous"``.
        dt_s: filter step; None → the log's median sampling interval. # [s]
        q, r: Q (per 0.01 s step when ``scale_q_with_dt``) and R of ``"kf"``; None → the paper's.
        scale_q_with_dt: scale Q by Δt / 0.01 s (``"kf"`` only; registry observers follow their own rule).
        min_segment_samples: drop on-bottom segments with fewer samples.
        min_segment_s: drop shorter on-bottom segments. # [s]
        compare_min_s: segments at least this long enter the agreement in ``summary.json``. # [s]
        figure: write ``replay.png``.
        allow_empty: return normally (batch jobs) when no on-bottom segment is found or the estimate is NaN on
            every on-bottom sample; by default that writes the outputs, then raises
            :class:`~drill_env.replay.diagnose.EmptyReplayError` with the reason (also in ``summary.json``).
    """

    observer: str = "kf"
    rig_source: str = "auto"
    rules: RigStateRules = field(default_factory=RigStateRules)
    dyn_elongation: str = "auto"
    dyn_ref_window_s: float = 300.0  # [s]
    ea_n: float | None = None  # [N]
    dl_static_m: float = 0.0  # [m]
    gating: str = "segments"
    dt_s: float | None = None  # [s]
    q: Any = None
    r: Any = None
    scale_q_with_dt: bool = True
    min_segment_samples: int = 2
    min_segment_s: float = 0.0  # [s]
    compare_min_s: float = 600.0  # [s]
    figure: bool = True
    allow_empty: bool = False

    def __post_init__(self) -> None:
        o = "replay"
        if not isinstance(self.observer, str) or not self.observer:
            raise ValueError(f"{o}: observer must be a name (str), got {self.observer!r}")
        if self.rig_source not in RIG_SOURCES:
            raise ValueError(f"{o}: rig_source must be one of {RIG_SOURCES}, got {self.rig_source!r}")
        if self.rules is None:
            object.__setattr__(self, "rules", RigStateRules())
        elif not isinstance(self.rules, RigStateRules):
            raise ValueError(f"{o}: rules must be a RigStateRules, got {type(self.rules).__name__}")
        if self.dyn_elongation not in DYN_MODES:
            raise ValueError(f"{o}: dyn_elongation must be one of {DYN_MODES}, got {self.dyn_elongation!r}")
        positive(o, "dyn_ref_window_s", self.dyn_ref_window_s, "s")
        if self.ea_n is not None:
            positive(o, "ea_n", self.ea_n, "N")
        check_range(o, "dl_static_m", self.dl_static_m, unit="m")
        if self.gating not in GATINGS:
            raise ValueError(f"{o}: gating must be one of {GATINGS}, got {self.gating!r}")
        if self.dt_s is not None:
            check_range(o, "dt_s", self.dt_s, 0.0, MAX_DT_S, lo_open=True, unit="s")
        object.__setattr__(self, "q", _cov(o, "q", self.q))
        object.__setattr__(self, "r", _cov(o, "r", self.r))
        for name in ("scale_q_with_dt", "figure", "allow_empty"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{o}: {name} must be true or false, got {getattr(self, name)!r}")
        n = self.min_segment_samples
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
            raise ValueError(f"{o}: min_segment_samples must be an integer >= 1, got {n!r}")
        non_negative(o, "min_segment_s", self.min_segment_s, "s")
        non_negative(o, "compare_min_s", self.compare_min_s, "s")

    @classmethod
    def from_kwargs(cls, observer: str = "kf", **kwargs: Any) -> ReplayOptions:
        """Options from the keyword arguments of :func:`~drill_env.replay.replay` (the 0.1 call style).

        Raises:
            ValueError: an unknown keyword (the message lists the allowed ones) or a bad value.
        """
        names = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(set(kwargs) - set(names))
        if unknown:
            raise ValueError(f"replay: unknown option(s) {unknown}; allowed: {', '.join(names)}")
        return cls(observer=observer, **kwargs)

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python form (for ``summary.json``)."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, np.ndarray):
                v = v.tolist()
            elif isinstance(v, RigStateRules):
                v = dataclasses.asdict(v)
            out[f.name] = v
        return out

    def replace(self, **changes: Any) -> ReplayOptions:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)


def merge(options: ReplayOptions | None, observer: str | None, kwargs: Mapping[str, Any]) -> ReplayOptions:
    """``options`` as given, or built from the keyword arguments; both at once is an error."""
    if options is None:
        return ReplayOptions.from_kwargs(observer or "kf", **dict(kwargs))
    if not isinstance(options, ReplayOptions):
        raise ValueError(f"replay: options must be a ReplayOptions, got {type(options).__name__}")
    if kwargs:
        raise ValueError(f"replay: give either options= or keyword options, not both (got {sorted(kwargs)})")
    if observer is not None and observer != options.observer:
        return options.replace(observer=observer)
    return options
