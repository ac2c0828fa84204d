"""Formation model: intrinsic specific energy ε and bit–rock friction by depth (layers), plus the paper's
time-varying ε sweep in 0–110 MPa (paper §5.1: "ε can be defined as a time-varying function with a wide range").
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numba as nb
import numpy as np

from drill_env.params._validate import check_range

EPS_MIN_PA = 1e6  # [Pa] ε = 0 is degenerate (no cutting, L_* → ∞, docs/physics.md §A.7)
EPS_MAX_PA = 400e6  # [Pa]


@nb.njit(cache=True, inline="always")
def layer_of(layers, depth_m: float):
    """The layer containing ``depth_m`` in one env's row of layer records (fields ``top_m`` ascending, padded with
    +inf after the last layer): the last layer whose top is ≤ depth (the first layer above its top). The one layer
    lookup of the compiled env."""
    k = 0
    for j in range(1, layers.shape[0]):
        if depth_m >= layers[j].top_m:
            k = j
        else:
            break
    return layers[k]


@dataclass(frozen=True)
class Layer:
    """One formation layer from ``top_m`` down to the next layer's top.

    Attributes:
        top_m: depth of the layer top, measured from the start of the section. # [m]
        rock_energy_pa: intrinsic specific energy ε. # [Pa]
        friction_mu: bit–rock friction coefficient μ at the wear flats in this rock. # [-]
        name: lithology label.
    """

    top_m: float  # [m]
    rock_energy_pa: float  # [Pa]
    friction_mu: float = 0.6  # [-]
    name: str = ""

    def __post_init__(self) -> None:
        check_range("Layer", "top_m", self.top_m, 0.0, 2e4, unit="m")
        check_range("Layer", "rock_energy_pa", self.rock_energy_pa, EPS_MIN_PA, EPS_MAX_PA, unit="Pa")
        check_range("Layer", "friction_mu", self.friction_mu, 0.0, 5.0)


@dataclass(frozen=True)
class Formation:
    """Layers sorted by depth; the first layer must start at 0 m (the section start)."""

    layers: tuple[Layer, ...]

    def __post_init__(self) -> None:
        if not isinstance(self.layers, tuple):
            object.__setattr__(self, "layers", tuple(self.layers))
        if not self.layers:
            raise ValueError("Formation.layers must hold at least one Layer")
        tops = [ly.top_m for ly in self.layers]
        if tops[0] != 0.0:
            raise ValueError(f"Formation.layers[0].top_m must be 0 m (section start), got {tops[0]!r}")
        if any(b <= a for a, b in itertools.pairwise(tops)):
            raise ValueError(f"Formation.layers top_m must be strictly increasing, got {tops}")

    @property
    def tops_m(self) -> np.ndarray:
        return np.array([ly.top_m for ly in self.layers])

    def index_at(self, depth_m: np.ndarray | float) -> np.ndarray:
        """Layer index at ``depth_m`` (depth below the section start; above 0 uses the first layer)."""
        return np.clip(
            np.searchsorted(self.tops_m, np.asarray(depth_m), side="right") - 1, 0, len(self.layers) - 1
        )

    def rock_energy_at(self, depth_m: np.ndarray | float) -> np.ndarray:
        """ε at depth. # [Pa]"""
        return np.array([ly.rock_energy_pa for ly in self.layers])[self.index_at(depth_m)]

    def friction_mu_at(self, depth_m: np.ndarray | float) -> np.ndarray:
        """Bit–rock μ at depth. # [-]"""
        return np.array([ly.friction_mu for ly in self.layers])[self.index_at(depth_m)]

    @classmethod
    def uniform(cls, rock_energy_pa: float, friction_mu: float = 0.6) -> Formation:
        return cls((Layer(0.0, rock_energy_pa, friction_mu, "uniform"),))

    @classmethod
    def default_sequence(cls) -> Formation:
        """The default scenario's section: soft shale, sandstone, a hard limestone stringer, shale (≈ 30 m)."""
        return cls(
            (
                Layer(0.0, 40e6, 0.55, "shale"),
                Layer(8.0, 70e6, 0.6, "sandstone"),
                Layer(16.0, 110e6, 0.65, "limestone"),
                Layer(22.0, 50e6, 0.55, "shale"),
            )
        )

    @classmethod
    def random(
        cls,
        rng: np.random.Generator,
        *,
        length_m: float = 40.0,
        n_layers: tuple[int, int] = (2, 6),
        rock_energy_pa: tuple[float, float] = (20e6, 110e6),
        friction_mu: tuple[float, float] = (0.45, 0.75),
    ) -> Formation:
        """A randomised layer sequence (domain randomisation); all draws come from ``rng``."""
        k = int(rng.integers(n_layers[0], n_layers[1] + 1))
        tops = np.sort(rng.uniform(0.0, length_m, size=k - 1)) if k > 1 else np.array([])
        tops = np.concatenate(([0.0], tops))
        tops = np.maximum.accumulate(tops + np.arange(k) * 1e-3)  # strictly increasing
        eps = rng.uniform(*rock_energy_pa, size=k)
        mu = rng.uniform(*friction_mu, size=k)
        return cls(
            tuple(
                Layer(float(t), float(e), float(m), f"layer{i}")
                for i, (t, e, m) in enumerate(zip(tops, eps, mu))
            )
        )


def paper_time_varying_rock_energy(t_s: np.ndarray | float, period_s: float = 1100.0) -> np.ndarray:
    """A time-varying ε sweeping the paper's 0–110 MPa range (paper §5.1). # [Pa]

    The paper gives the range, not the function. This one steps through five formations of 1/5 of ``period_s``
    each with 20 s linear transitions: 20, 60, 110, 40, 85 MPa (ε = 0 is degenerate, so the floor is 20 MPa).
    """
    levels = np.array([20e6, 60e6, 110e6, 40e6, 85e6])
    seg = period_s / len(levels)
    t = np.asarray(t_s, dtype=np.float64) % period_s
    k = np.minimum((t // seg).astype(int), len(levels) - 1)
    frac = np.clip((t - k * seg) / 20.0, 0.0, 1.0)
    prev = levels[(k - 1) % len(levels)]
    return prev + (levels[k] - prev) * frac
