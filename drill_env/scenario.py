"""A named, reproducible drilling scenario: :class:`Scenario` (formation, randomisation, connections, episode
length, initial wear, pump rate), below both the log readers (:mod:`drill_env.io` builds scenarios from real logs)
and the environment (:mod:`drill_env.envs` runs them; ``drill_env.envs.Scenario`` is this class).

:meth:`Scenario.from_log` and :meth:`Scenario.from_toml` use the constructors that :mod:`drill_env.io` registers
(:func:`register_loader`) when it is imported; ``drill_env.envs`` imports them, so the methods work wherever the env
does, and this module imports nothing above the physics.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from drill_env.params._validate import check_range, non_negative
from drill_env.physics.formation import Formation

__all__ = ["Scenario", "register_loader"]

_LOADERS: dict[str, Callable[..., Any]] = {}


def register_loader(kind: str, fn: Callable[..., Any]) -> None:
    """Make ``fn`` the constructor behind ``Scenario.from_<kind>`` (``"log"``: ``fn(log, mapping, **kwargs)``;
    ``"toml"``: ``fn(path)``); returns a :class:`Scenario`."""
    if kind not in ("log", "toml"):
        raise ValueError(f"register_loader: kind must be 'log' or 'toml', got {kind!r}")
    _LOADERS[kind] = fn


def _loader(kind: str) -> Callable[..., Any]:
    try:
        return _LOADERS[kind]
    except KeyError:
        raise RuntimeError(
            f"Scenario.from_{kind} needs drill_env.io: import drill_env.io (or drill_env.envs) first"
        ) from None


@dataclass(frozen=True)
class Scenario:
    """A named, reproducible drilling scenario.

    Attributes:
        name: identifier used in ``reset(options={"scenario": name})``.
        formation: the layer sequence; ``None`` draws a random one per reset.
        randomize: domain randomisation per reset (formation, bit–rock friction, initial bit wear, sensor noise).
        connection_interval_s: time between connections / off-bottom phases (0: none).
        connection_duration_s: pick-up + in-slips + slack-off time of one connection.
        duration_s: episode length before truncation.
    """

    name: str = "default"
    formation: Formation | None = field(default_factory=Formation.default_sequence)
    randomize: bool = False
    connection_interval_s: float = 0.0  # [s]
    connection_duration_s: float = 90.0  # [s]
    duration_s: float = 1800.0  # [s]
    initial_wear_flat_m: float = 1.2e-3  # [m] Table 2's l
    pump_rate_m3_per_s: float = (
        0.0  # [m³/s] mud pump rate while drilling (0 during connections); it loads the
    )
    # distributed string through the hydraulic force of eq. 6 (the lumped model has no hydraulics)

    def __post_init__(self) -> None:
        o = type(self).__name__
        non_negative(o, "connection_interval_s", self.connection_interval_s, "s")
        check_range(o, "connection_duration_s", self.connection_duration_s, 30.0, 3600.0, unit="s")
        check_range(o, "duration_s", self.duration_s, 1.0, 7 * 86400.0, unit="s")
        check_range(o, "initial_wear_flat_m", self.initial_wear_flat_m, 0.0, 0.05, unit="m")
        check_range(o, "pump_rate_m3_per_s", self.pump_rate_m3_per_s, 0.0, 0.2, unit="m³/s")
        if self.formation is None and not self.randomize:
            raise ValueError("Scenario.formation may be None only with randomize=True")
        if 0 < self.connection_interval_s <= self.connection_duration_s:
            raise ValueError("Scenario.connection_interval_s must exceed connection_duration_s (or be 0)")

    @classmethod
    def from_log(cls, log: object, mapping: object = None, **kwargs: object) -> Scenario:
        """A scenario whose formation ε(depth) is calibrated on a real log (:func:`drill_env.io.scenario_from_log`:
        Teale's MSE with the bit's friction handled as in the RGD law); ``kwargs`` go to the calibration."""
        return _loader("log")(log, mapping, **kwargs)

    @classmethod
    def from_toml(cls, path: object) -> Scenario:
        """A scenario saved as TOML (``drill-env scenario from-log LOG --out FILE.toml``;
        :mod:`drill_env.io.scenario_toml`)."""
        return _loader("toml")(path)
