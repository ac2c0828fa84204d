"""State estimation: a generic batched linear Kalman filter and the paper's ROP estimator (eqs. 30–47).

Nothing here imports gymnasium.
"""

from drill_env.estimation.kalman import (
    KalmanFilter,
    SteadyState,
    kf_predict,
    kf_predict_inplace,
    kf_run,
    kf_update,
    kf_update_inplace,
    observability_matrix,
    steady_state_gain,
    validate_model,
)
from drill_env.estimation.rop_kf import (
    PAPER_DT_S,
    PAPER_Q_DIAG,
    PAPER_R_DIAG,
    STATE_FIELDS,
    RopKalmanFilter,
    default_P0,
    q_at_rate,
    rop_model,
)

__all__ = [
    "PAPER_DT_S",
    "PAPER_Q_DIAG",
    "PAPER_R_DIAG",
    "STATE_FIELDS",
    "KalmanFilter",
    "RopKalmanFilter",
    "SteadyState",
    "default_P0",
    "kf_predict",
    "kf_predict_inplace",
    "kf_run",
    "kf_update",
    "kf_update_inplace",
    "observability_matrix",
    "q_at_rate",
    "rop_model",
    "steady_state_gain",
    "validate_model",
]
