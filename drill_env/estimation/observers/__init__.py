"""ROP observers behind one interface (reset, step with a sample or a missing one, state and covariance).

Model-free baselines (raw differentiation of measured or corrected depth, moving average, causal
Savitzky–Golay, alpha–beta tracker), the paper's Kalman filter (paper and tuned Q/R), its variants (no
dynamic-elongation channel, steady-state gain, adaptive Q/R), nonlinear filters (UKF, particle filter) and the
RTS smoother as the offline upper bound. Build them by name with :func:`make_observer`; :data:`OBSERVERS`
lists the names.
"""

from drill_env.estimation.observers.base import (
    Observer,
    ObserverLike,
    check_int,
    check_real,
    parse_measurement,
)
from drill_env.estimation.observers.kinematic import (
    AlphaBetaTracker,
    MovingAverage,
    RawDifferentiator,
    SavitzkyGolay,
)
from drill_env.estimation.observers.linear import AdaptiveKF, NoDynKF, RopKF, RTSSmoother, SteadyStateKF
from drill_env.estimation.observers.model import ModelObserver
from drill_env.estimation.observers.nonlinear import ProcessModel
from drill_env.estimation.observers.particle import ParticleFilter
from drill_env.estimation.observers.registry import DESCRIPTIONS, OBSERVERS, make_observer
from drill_env.estimation.observers.ukf import UnscentedKF

__all__ = [
    "DESCRIPTIONS",
    "OBSERVERS",
    "AdaptiveKF",
    "AlphaBetaTracker",
    "ModelObserver",
    "MovingAverage",
    "NoDynKF",
    "Observer",
    "ObserverLike",
    "ParticleFilter",
    "ProcessModel",
    "RTSSmoother",
    "RawDifferentiator",
    "RopKF",
    "SavitzkyGolay",
    "SteadyStateKF",
    "UnscentedKF",
    "check_int",
    "check_real",
    "make_observer",
    "parse_measurement",
]
