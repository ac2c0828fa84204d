"""Running an ROP observer over one chunk of the regular grid: the paper's filter or a registry observer.

``"kf"`` is the paper's Kalman filter (eqs. 30–47, Q/R of Table 3, i.e. the registry's ``kf_paper``) run over the
whole chunk in one compiled call (:meth:`drill_env.estimation.RopKalmanFilter.filter`), with x̂(−1) consistent
with the first samples. Every other name — a registry name, ``module:Class`` or an installed entry point of the
group ``drill_env.observers`` (:func:`~drill_env.estimation.observers.registry.resolve_observer`) — is built at the
replay's step, bound to the log's :class:`~drill_env.estimation.spec.SensorSpec` (:func:`log_spec`: the fields
the log fills) and stepped slot by slot through the :class:`~drill_env.estimation.observers.Observer` interface
with the whole sample in ``self.measurement`` (:func:`log_measurements`, from the mapping's channels).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = [
    "KF_ALIAS",
    "available_observers",
    "check_observer",
    "log_measurements",
    "log_spec",
    "run_kf",
    "run_registry",
]

#: The replay's own name of the paper's filter (compiled fast path, the same model as ``kf_paper``).
KF_ALIAS = "kf"


def available_observers() -> list[str]:
    """``"kf"`` (the paper's filter, compiled fast path), the observer registry's names and the installed entry
    points of ``drill_env.observers`` (``module:Class`` also works)."""
    # imported on use: ``drill-env --help`` builds the replay parser and should not compile the observers
    from drill_env.estimation.observers.registry import available_observers as names

    return [KF_ALIAS, *(n for n in names() if n != KF_ALIAS)]


def log_measurements(log: Any, md_m: np.ndarray, dl_dyn_m: np.ndarray, dt_s: float) -> np.ndarray:
    """The measurement records (one per log sample, :data:`~drill_env.estimation.spec.MEASUREMENT_DTYPE`) from the
    log's canonical channels: time, the replay's measured depth and ΔL_dyn (y2), the WOB channel (as the rig's
    corrected WOB; ``wob_naive_kn`` stays NaN), hook load, torque, rotary speed, pump rate, block position; NaN
    where the log lacks a channel."""
    from drill_env.units import KN, KNM, RPM

    rec = empty_measurements(log.n_samples)
    rec["t_s"], rec["dt_s"], rec["md_m"], rec["dl_dyn_m"] = log.time_s, dt_s, md_m, dl_dyn_m
    for field, channel, scale in (
        ("wob_kn", "wob", KN),
        ("hookload_kn", "hookload", KN),
        ("torque_knm", "torque", KNM),
        ("rpm", "rpm", RPM),
        ("pump_m3_per_s", "flow_in", 1.0),
        ("block_position_m", "block_position", 1.0),
    ):
        v = log.get(channel)
        if v is not None:
            rec[field] = np.asarray(v, dtype=np.float64) / scale
    return rec


def empty_measurements(n: int) -> np.ndarray:
    """``n`` measurement records, every field NaN (imported on use)."""
    from drill_env.estimation.spec import empty_measurements as empty

    return empty(n)


def log_spec(rec: np.ndarray | None, dt_s: float) -> Any:
    """The :class:`~drill_env.estimation.spec.SensorSpec` of a replay at step ``dt_s``: the fields of ``rec``
    with a finite value somewhere (all fields when None); bit radius and compliance unknown (NaN)."""
    from drill_env.estimation.spec import MEASUREMENT_FIELDS, SensorSpec

    fields = (
        MEASUREMENT_FIELDS
        if rec is None
        else tuple(f for f in MEASUREMENT_FIELDS if np.isfinite(rec[f]).any())
    )
    return SensorSpec(dt_s=dt_s, channels=fields, source="replay")


def make(name: str, dt_s: float, spec: Any = None) -> Any:
    """Observer ``name`` (registry, ``module:Class``, entry point) built for step ``dt_s`` and bound to ``spec``
    (default: :func:`log_spec` with every field); ValueError naming it when it is unknown or refuses the spec."""
    from drill_env.estimation.observers.base import bind_observer
    from drill_env.estimation.observers.registry import resolve_observer

    try:
        entry = resolve_observer(name)
        obs = entry.build(dt_s)
        bind_observer(obs, spec if spec is not None else log_spec(None, dt_s), entry.label)
    except ValueError as exc:
        raise ValueError(
            f"replay: observer {name!r} not available ({exc}); available: {', '.join(available_observers())}, "
            "module:Class"
        ) from None
    return obs


def check_observer(name: str, dt_s: float, spec: Any = None) -> None:
    """Fail early, before any work, for an observer that cannot be built at ``dt_s`` or bound to ``spec``."""
    if name != KF_ALIAS:
        make(name, dt_s, spec)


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


def run_registry(
    name: str, ys: np.ndarray, dt_s: float, meas: np.ndarray | None = None, spec: Any = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Observer ``name`` bound to ``spec`` and stepped slot by slot from its reset state (MD̃ is re-zeroed by the
    caller), with ``meas`` (the slots' measurement records, or None) as ``self.measurement``.

    ROP is ``rop_m_per_s``, its σ ``sqrt(P[0, 0])`` when the observer has a covariance, ΔL_dyn the
    ``dl_dyn_m`` state when it has one; an offline observer (``offline``, the RTS smoother) reports its
    ``smoothed()`` trajectory.
    """
    from drill_env.estimation.observers.base import feed

    obs = make(name, dt_s, spec)
    obs.reset()
    fields = tuple(getattr(obs, "state_fields", ("rop_m_per_s", "dz_bit_m")))
    i_dl = fields.index("dl_dyn_m") if "dl_dyn_m" in fields else None
    rop, std, dl = (np.full(len(ys), np.nan) for _ in range(3))
    for k, y in enumerate(ys):
        feed(obs, None if not np.any(np.isfinite(y)) else y.copy(), None if meas is None else meas[k])
        rop[k] = float(obs.rop_m_per_s)
        if i_dl is not None:
            dl[k] = np.asarray(obs.x, dtype=np.float64).reshape(-1)[i_dl]
        P = getattr(obs, "P", None)
        if P is not None:
            std[k] = float(np.sqrt(max(float(np.asarray(P)[0, 0]), 0.0)))
    if getattr(obs, "offline", False):
        xs, Ps = (np.asarray(a) for a in obs.smoothed())
        if xs.shape[0] == len(ys):
            rop = xs[:, 0].copy()
            dl = xs[:, i_dl].copy() if i_dl is not None else dl
            std = np.sqrt(np.maximum(Ps[:, 0, 0], 0.0)) if Ps.ndim == 3 else std
    return rop, std, dl
