"""Domain randomisation you can set: :class:`DomainRandomization`, drawn at every reset (no gymnasium).

``gym.make("drill_env/RopControl-v0", randomization=DomainRandomization(...))`` (or
``DrillingEnvConfig(randomization=...)``) draws, per episode, what the instance sets; a field set to ``None`` is not
randomised (the scenario's value holds). A scenario with ``randomize=True`` (``"random"``,
``drill_env/RopControlRandom-v0``) uses ``DomainRandomization()`` when the config sets none: the default instance
*is* that scenario's randomisation, draw for draw (the goldens pin it).

Draws come from the env's own generators (child generators of its ``np_random``, :meth:`BatchDrillingSim.reset`):
the formation from the formation generator (:meth:`DomainRandomization.formation`), everything else from the
disturbance generator in field order (:meth:`DomainRandomization.draw`), after the heave phase of a floating rig;
an unset field draws nothing, so setting one never changes the draws of the fields before it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, NamedTuple

import numpy as np

from drill_env.physics.formation import Formation, Layer

Range = tuple[float, float]

# the allowed bounds of every range field: (lowest lo, highest hi, unit)
_BOUNDS: dict[str, tuple[float, float, str]] = {
    "n_layers": (1, 32, "layers"),
    "layer_thickness_m": (0.1, 1000.0, "m"),
    "rock_energy_pa": (1e6, 500e6, "Pa"),
    "friction_mu": (0.05, 2.0, "-"),
    "initial_wear_factor": (0.0, 5.0, "-"),
    "wear_rate_factor": (0.0, 10.0, "-"),
    "sensor_noise_factor": (0.0, 10.0, "-"),
    "hookload_offset_n": (-50e3, 50e3, "N"),
    "torque_offset_nm": (-10e3, 10e3, "N·m"),
    "autodriller_gain_factor": (0.1, 10.0, "-"),
    "string_friction_factor": (0.0, 3.0, "-"),
    "inclination_factor": (0.5, 1.5, "-"),
}


class Draw(NamedTuple):
    """One episode's draws from the disturbance generator (1 or 0 where a field is not randomised)."""

    initial_wear_factor: float = 1.0  # [-] on Scenario.initial_wear_flat_m
    sensor_noise_factor: float = 1.0  # [-] on every random sensor error magnitude
    wear_rate_factor: float = 1.0  # [-] on the wear coefficient
    hookload_offset_n: float = 0.0  # [N] added to the hook-load sensor's calibration offset
    torque_offset_nm: float = 0.0  # [N·m] added to the surface-torque sensor's calibration offset
    autodriller_gain_factor: float = 1.0  # [-] on the autodriller's K_p and K_i
    string_friction_factor: float = 1.0  # [-] on the distributed string's friction factors
    inclination_factor: float = 1.0  # [-] on the distributed string's survey inclinations


@dataclass(frozen=True)
class DomainRandomization:
    """What an episode draws at reset; every range is (lo, hi), drawn uniformly, ``None`` = not randomised.

    The default instance is the ``random`` scenario's randomisation (2–6 layers over 40 m, ε 20–110 MPa, μ
    0.45–0.75, the initial wear × 0.8–2, the sensor noise × 0.5–2).

    Attributes:
        n_layers: formation layer count, inclusive integer range; ``None``: the scenario's formation. # [layers]
        section_length_m: the layer tops are uniform over this length below the bit (when ``layer_thickness_m``
            is None). # [m]
        layer_thickness_m: layer thicknesses drawn uniformly in this range instead (tops at their sums). # [m]
        rock_energy_pa: intrinsic specific energy ε of each layer. # [Pa]
        friction_mu: bit–rock friction μ of each layer. # [-]
        initial_wear_factor: factor on the scenario's initial wear flat. # [-]
        wear_rate_factor: factor on the wear coefficient (abrasiveness), per episode. # [-]
        sensor_noise_factor: factor on every random sensor error (noise, drift, calibration-offset σ). # [-]
        hookload_offset_n: hook-load calibration offset (the weight indicator is tared through it). # [N]
        torque_offset_nm: surface-torque calibration offset. # [N·m]
        autodriller_gain_factor: factor on the autodriller's K_p and K_i (the rig's tuning). # [-]
        string_friction_factor: factor on the along-string friction factors (distributed string only). # [-]
        inclination_factor: factor on the survey inclinations of the well path, the string geometry of a
            deviated well (distributed string only; the rig's WOB correction and depth model keep the planned
            path). # [-]
    """

    n_layers: tuple[int, int] | None = (2, 6)  # [layers]
    section_length_m: float = 40.0  # [m]
    layer_thickness_m: Range | None = None  # [m]
    rock_energy_pa: Range = (20e6, 110e6)  # [Pa]
    friction_mu: Range = (0.45, 0.75)  # [-]
    initial_wear_factor: Range | None = (0.8, 2.0)  # [-]
    sensor_noise_factor: Range | None = (0.5, 2.0)  # [-]
    wear_rate_factor: Range | None = None  # [-]
    hookload_offset_n: Range | None = None  # [N]
    torque_offset_nm: Range | None = None  # [N·m]
    autodriller_gain_factor: Range | None = None  # [-]
    string_friction_factor: Range | None = None  # [-]
    inclination_factor: Range | None = None  # [-]

    def __post_init__(self) -> None:
        for name, (lo, hi, unit) in _BOUNDS.items():
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, _check_range(name, value, lo, hi, unit, name == "n_layers"))
        s = self.section_length_m
        if isinstance(s, bool) or not isinstance(s, (int, float)) or not (0.0 < s <= 10_000.0):
            raise ValueError(f"DomainRandomization.section_length_m must be in (0, 10000] m, got {s!r}")

    @property
    def randomizes_formation(self) -> bool:
        return self.n_layers is not None

    @property
    def needs_distributed_string(self) -> tuple[str, ...]:
        """The fields set that only a distributed string has."""
        return tuple(
            f for f in ("string_friction_factor", "inclination_factor") if getattr(self, f) is not None
        )

    def formation(self, rng: np.random.Generator) -> Formation:
        """A formation drawn from ``rng``."""
        if self.n_layers is None:
            raise ValueError(
                "DomainRandomization.formation: n_layers is None (the formation is not randomised)"
            )
        lo, hi = self.n_layers
        if self.layer_thickness_m is None:
            return Formation.random(rng, length_m=self.section_length_m, n_layers=(int(lo), int(hi)),
                                    rock_energy_pa=self.rock_energy_pa, friction_mu=self.friction_mu)  # fmt: skip
        k = int(rng.integers(lo, hi + 1))
        thick = rng.uniform(*self.layer_thickness_m, size=k)
        tops = np.concatenate(([0.0], np.cumsum(thick)[:-1]))
        eps = rng.uniform(*self.rock_energy_pa, size=k)
        mu = rng.uniform(*self.friction_mu, size=k)
        return Formation(tuple(Layer(float(t), float(e), float(m), f"layer{i}")
                               for i, (t, e, m) in enumerate(zip(tops, eps, mu))))  # fmt: skip

    def draw(self, rng: np.random.Generator) -> Draw:
        """One episode's :class:`Draw` from ``rng``: one uniform per set field, in :class:`Draw`'s order."""
        values = {}
        for name in Draw._fields:
            r = getattr(self, name)
            if r is not None:
                values[name] = float(rng.uniform(r[0], r[1]))
        return Draw(**values)

    def describe(self) -> str:
        """The set fields as ``name=(lo, hi)`` text (for run records)."""
        parts = []
        for f in fields(self):
            v = getattr(self, f.name)
            if v is not None:
                parts.append(f"{f.name}={v}")
        return ", ".join(parts)


def _check_range(name: str, value: object, lo: float, hi: float, unit: str, integer: bool) -> tuple:
    """``value`` as a (lo, hi) tuple inside [lo, hi] of the field, or a one-line ValueError naming both."""
    kind = "integers" if integer else "numbers"
    allowed = f"{lo:g} <= lo <= hi <= {hi:g}" + (f" {unit}" if unit not in ("-", "layers") else "")
    msg = f"DomainRandomization.{name} must be a range (lo, hi) of {kind} with {allowed}, or None; got {value!r}"
    a: Any
    b: Any
    try:
        a, b = value  # type: ignore[misc]
    except (TypeError, ValueError):
        raise ValueError(msg) from None
    for x in (a, b):
        if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)):
            raise ValueError(msg)
        if integer and float(x) != int(x):
            raise ValueError(msg)
        if not math.isfinite(float(x)):
            raise ValueError(msg)
    if not (lo <= a <= b <= hi):
        raise ValueError(msg)
    return (int(a), int(b)) if integer else (float(a), float(b))


def randomization_of(config: object, scenario: object) -> DomainRandomization | None:
    """What a reset of ``config`` into ``scenario`` randomises: the config's instance, else the default one for a
    scenario with ``randomize=True``, else nothing."""
    dr = getattr(config, "randomization", None)
    if dr is not None:
        return dr
    return DEFAULT if getattr(scenario, "randomize", False) else None


DEFAULT = DomainRandomization()

__all__ = ["DEFAULT", "DomainRandomization", "Draw", "randomization_of"]
