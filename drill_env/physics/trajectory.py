"""The well trajectory (minimum curvature) lives in :mod:`drill_env.params.trajectory` since issue 22 (a survey is a
parameter of the well, and parameters import nothing from the physics); this module re-exports it."""

from drill_env.params.trajectory import Trajectory, TrajectoryElements

__all__ = ["Trajectory", "TrajectoryElements"]
