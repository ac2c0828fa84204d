"""The names of the closed-loop observer benchmark (:mod:`drill_env.observer_bench.closed_loop`): its observer
labels and how each is run (:func:`observer_setting`), the truth injected for the ``truth`` oracle
(:func:`inject_truth`), the defaults and the per-cell metrics."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np

__all__ = [
    "DEFAULT_CONTROLLERS",
    "DEFAULT_OBSERVERS",
    "DEFAULT_SCENARIOS",
    "METRICS",
    "ObserverSetting",
    "available_observers",
    "inject_truth",
    "observer_label",
    "observer_setting",
]

TRUTH, TRUE_OBS, RAW, MEASURED, REFERENCE = "truth", "true_obs", "raw", "measured", "kf_paper"
ORACLE = "oracle"  # the reference controller: planned on the true formation, run once per (scenario, seed)
ORACLES = (TRUTH, TRUE_OBS)  # not estimators: not ranked
RAW_ESTIMATOR = "raw_diff_md"
DEFAULT_SCENARIOS = ("default", "heave", "rig_1hz", "hookload_drift")
DEFAULT_CONTROLLERS = ("rop_seeker", "extremum_seeking", "constant_best")
DEFAULT_OBSERVERS = (TRUTH, TRUE_OBS, "kf_paper", "kf_tuned", "kf_no_dyn", "ukf", "alpha_beta", MEASURED, RAW)
QUICK_SCENARIOS = ("heave", "hookload_drift")
QUICK_OBSERVERS = (TRUTH, "kf_paper", "alpha_beta", RAW)
DEFAULT_SEED_BASE = 300_000  # disjoint from training (0…), EvalCallback (10000…) and evaluate (100000…)
SSI_THRESHOLD = 0.5  # [-] stick-slip severity counted as stick-slip time (training.evaluate's threshold)
RMSE_SETTLE_S = 30.0  # [s] the observers' start-up transient left out of the ROP RMSE
METRICS = (
    "footage_rate_m_per_h",
    "rop_rmse_m_per_h",
    "stick_slip_time_frac",
    "cost",
    "metres_drilled",
    "episode_s",
    "torque_trip",
    "worn_out",
    "mean_wob_kn",
    "mean_rpm",
    "env_steps_per_s",
)


def available_observers() -> tuple[str, ...]:
    """Names :func:`observer_setting` accepts: ``truth``, ``true_obs``, ``raw``, ``measured`` and the causal
    registry names (``module:Class`` and entry points of ``drill_env.observers`` also work)."""
    from drill_env.envs.estimator import causal_observers

    return (TRUTH, TRUE_OBS, RAW, MEASURED, *causal_observers())


def observer_label(name: str) -> str:
    """The row label of an observer name: the name itself, or for ``module:Class`` / an entry point the entry's
    name (:func:`~drill_env.estimation.observers.registry.resolve_observer`)."""
    if name in available_observers():
        return name
    from drill_env.estimation.observers.registry import resolve_observer

    return resolve_observer(name).label


class ObserverSetting(NamedTuple):
    """How a cell of an observer label is run."""

    estimator: str  # DrillingEnvConfig.estimator
    observation: str  # DrillingEnvConfig.observation
    rop_read_from: str  # info key of the ROP the controller reads (for its RMSE)
    inject_truth: bool  # replace the estimate rows by the truth before the controller reads them


def observer_setting(name: str) -> ObserverSetting:
    """The :class:`ObserverSetting` of an observer label (module docstring).

    Raises:
        ValueError: for an unknown name, listing the available ones.
    """
    if name == TRUTH:
        return ObserverSetting(REFERENCE, "estimated", "rop_true_m_per_h", True)
    if name == TRUE_OBS:
        return ObserverSetting(REFERENCE, "true", "rop_true_m_per_h", False)
    if name == RAW:
        return ObserverSetting(RAW_ESTIMATOR, "estimated", "rop_est_m_per_h", False)
    if name == MEASURED:
        return ObserverSetting(REFERENCE, "measured", "rop_measured_m_per_h", False)
    names = available_observers()
    if name not in names:
        from drill_env.envs.estimator import check_estimator

        try:
            check_estimator(name)
        except ValueError as exc:
            raise ValueError(
                f"observer must be one of {names}, module:Class or an entry point, got {name!r}{_reason(exc)}"
            ) from None
    return ObserverSetting(name, "estimated", "rop_est_m_per_h", False)


def inject_truth(obs: np.ndarray, info: dict[str, np.ndarray], hole_depth0_m: float) -> np.ndarray:
    """The observation with its five estimate rows (ROP, its std, depth drilled, ΔL_dyn, its std) replaced by
    the truth of ``info`` (standard deviations 0), clipped to the observation bounds as the env clips."""
    from drill_env.envs.observation import OBS_FIELDS

    out = np.array(obs, dtype=np.float32, copy=True)
    true_rows = (
        info["rop_true_m_per_h"],
        np.zeros_like(info["rop_true_m_per_h"]),
        info["bit_depth_true_m"] - hole_depth0_m,
        info["dl_dyn_true_m"],
        np.zeros_like(info["rop_true_m_per_h"]),
    )
    for j, v in enumerate(true_rows):
        lo, hi = OBS_FIELDS[j][2], OBS_FIELDS[j][3]
        out[:, j] = np.clip(np.nan_to_num(np.asarray(v, dtype=np.float64)), lo, hi)
    return out


def _reason(exc: ValueError) -> str:
    """The part of an error worth repeating after "unknown name": not a second list of names."""
    text = str(exc)
    return (
        "" if text.startswith(("unknown", "DrillingEnvConfig")) or "must be one of" in text else f" ({text})"
    )


def _check_names(
    kind: str, given: Sequence[str], allowed: Sequence[str], check: Callable[[str], str] | None = None
) -> list[str]:
    """``given`` checked against ``allowed`` or, with ``check`` (a name -> its row label, ValueError when it is
    not usable), by it; ValueError listing the unknown names, or two names with one label."""
    given = list(given)
    if not given:
        raise ValueError(f"{kind}: at least one name is needed; choose from {sorted(allowed)}")
    bad, why, labels = [], [], []
    for g in given:
        if g in allowed:
            labels.append(g)
            continue
        try:
            if check is None:
                raise ValueError("unknown")
            labels.append(check(g))
        except ValueError as exc:
            bad.append(g)
            why.append(_reason(exc))
    if bad:
        outside = ", module:Class or an entry point" if check is not None else ""
        raise ValueError(
            f"{kind}: unknown name(s) {bad}; choose from {sorted(allowed)}{outside}{''.join(why)}"
        )
    dup = sorted({g for g in labels if labels.count(g) > 1})
    if dup:
        raise ValueError(f"{kind}: name(s) {dup} given more than once")
    return given


def _observer_check(name: str) -> str:
    label = observer_label(name)  # an outside observer that does not import fails here, saying why
    observer_setting(name)  # an offline one here, before any episode
    return label
