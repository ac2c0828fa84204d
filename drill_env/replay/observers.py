"""Running an ROP observer over one chunk of the regular grid: the paper's filter or a registry observer.

``"kf"`` is the paper's Kalman filter (eqs. 30–47, Q/R of Table 3, i.e. the registry's ``kf_paper``) run over the
whole chunk in one compiled call (:meth:`drill_env.estimation.RopKalmanFilter.filter`), with x̂(−1) consistent
with the first samples. Every other name is built by :func:`drill_env.estimation.observers.make_observer` and
stepped slot by slot through the :class:`~drill_env.estimation.observers.Observer` interface.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["KF_ALIAS", "available_observers", "check_observer", "run_kf", "run_registry"]

#: The replay's own name of the paper's filter (compiled fast path, the same model as ``kf_paper``).
KF_ALIAS = "kf"


def _registry() -> tuple[tuple[str, ...], Any]:
    # imported on use: ``drill-env --help`` builds the replay parser and should not compile the observers
    from drill_env.estimation.observers import OBSERVERS, make_observer

    return tuple(OBSERVERS), make_observer


def available_observers() -> list[str]:
    """``"kf"`` (the paper's filter, compiled fast path) and the names of the observer registry."""
    names, _ = _registry()
    return [KF_ALIAS, *(n for n in names if n != KF_ALIAS)]


def make(name: str, dt_s: float) -> Any:
    """The registry observer ``name`` for step ``dt_s``; ValueError listing the names when it is unknown."""
    _, make_observer = _registry()
    try:
        return make_observer(name, dt_s)
    except ValueError as exc:
        raise ValueError(
            f"replay: observer {name!r} not available ({exc}); available: {', '.join(available_observers())}"
        ) from None


def check_observer(name: str, dt_s: float) -> None:
    """Fail early, before any work, for an observer that cannot be built at ``dt_s``."""
    if name != KF_ALIAS:
        make(name, dt_s)


def run_kf(
    ys: np.ndarray, dt_s: float, q: Any, r: Any, scale_q: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The paper's filter on one chunk: (ROP [m/s], its σ [m/s], ΔL_dyn [m]) per slot.

    x̂(−1) = [0, y1 + y2, y2, 0] from the first finite samples (Δz_bit = y1 + ΔL_dyn, eq. 35); the ROP prior 0
    with the broad default P0.
    """
    from drill_env.estimation import RopKalmanFilter, rop_model
    from drill_env.estimation.rop_kf import q_at_rate

    if scale_q:  # Q given per 0.01 s step (the paper's); a random walk's variance grows linearly with time
        q = q_at_rate(rop_model(dt_s, q, r)[2], dt_s)

    y2_0 = ys[:, 1][np.isfinite(ys[:, 1])]
    dl0 = float(y2_0[0]) if y2_0.size else 0.0
    y1_0 = ys[:, 0][np.isfinite(ys[:, 0])]
    x0 = [0.0, (float(y1_0[0]) if y1_0.size else 0.0) + dl0, dl0, 0.0]
    kf = RopKalmanFilter(dt_s, q=q, r=r, x0=x0)
    xs, pdiag = kf.filter(ys, return_cov_diag=True)
    return xs[:, 0], np.sqrt(np.maximum(pdiag[:, 0], 0.0)), xs[:, 2]


def run_registry(name: str, ys: np.ndarray, dt_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A registry observer stepped slot by slot from its reset state (MD̃ is re-zeroed by the caller).

    ROP is ``rop_m_per_s``, its σ ``sqrt(P[0, 0])`` when the observer has a covariance, ΔL_dyn the
    ``dl_dyn_m`` state when it has one; an offline observer (``offline``, the RTS smoother) reports its
    ``smoothed()`` trajectory.
    """
    obs = make(name, dt_s)
    obs.reset()
    fields = tuple(obs.state_fields)
    i_dl = fields.index("dl_dyn_m") if "dl_dyn_m" in fields else None
    rop, std, dl = (np.full(len(ys), np.nan) for _ in range(3))
    for k, y in enumerate(ys):
        obs.step(None if not np.any(np.isfinite(y)) else y.copy())
        rop[k] = float(obs.rop_m_per_s)
        if i_dl is not None:
            dl[k] = np.asarray(obs.x, dtype=np.float64).reshape(-1)[i_dl]
        P = obs.P
        if P is not None:
            std[k] = float(np.sqrt(max(float(np.asarray(P)[0, 0]), 0.0)))
    if obs.offline:
        xs, Ps = (np.asarray(a) for a in obs.smoothed())
        if xs.shape[0] == len(ys):
            rop = xs[:, 0].copy()
            dl = xs[:, i_dl].copy() if i_dl is not None else dl
            std = np.sqrt(np.maximum(Ps[:, 0, 0], 0.0)) if Ps.ndim == 3 else std
    return rop, std, dl
