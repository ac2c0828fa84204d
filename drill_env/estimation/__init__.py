"""State estimation: a generic batched linear Kalman filter and the paper's ROP estimator (eqs. 30–47).

The package's public names are those of :mod:`~drill_env.estimation.kalman` and
:mod:`~drill_env.estimation.rop_kf` (their ``__all__``). Nothing here imports gymnasium.
"""

from drill_env.estimation import kalman, rop_kf
from drill_env.estimation.kalman import *  # noqa: F403  (kalman.__all__)
from drill_env.estimation.rop_kf import *  # noqa: F403  (rop_kf.__all__)

__all__ = kalman.__all__ + rop_kf.__all__
