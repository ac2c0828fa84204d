"""ROP models on a real well by the USROP paper's "train while drilling" protocol.

Tunkiel, Sui & Wiktorski (2021, *Reference dataset for rate of penetration benchmarking*, J. Pet. Sci. Eng. 196,
108069; their ``Code/continuous.py``): a model is fitted on the first N samples of the well, predicts the next
``increment`` = 577, then N grows by 577 and it is fitted again, until the well ends; N starts at 577. Every
prediction is of samples deeper than anything the model saw. Errors over all predictions:
MAE [m/h] and MAPE [%] (|error| / ROP of the log, rows with ROP > 0).

Models (rows of ``rop_models.csv``):

* ``physics``: the env's drilling law, the RGD steady state with W and Ω imposed (PHYSICS.md §A.4 (ii), paper
  eqs. 18–19), V = (W − W_f) Ω / (2π ζ a ε), on the model's bit with the log's WOB mapped onto it per unit bit
  radius (the log's hole diameter; :mod:`drill_env.io.holesize`). ε is calibrated on the past: on the last
  ``physics_window`` training samples (the rock just drilled; the protocol's own 577 by default) V = x/ε with
  x = (W − W_f) Ω / (2π ζ a), and 1/ε is the value that minimises the mean absolute ROP error there (the
  x-weighted median of V/x: the benchmark's metric is the MAE), clipped to the env's range [1, 400] MPa. It sees
  WOB, RPM and the bit size only.
* ``physics_all_past``: the same with ε the median over every training sample.
* ``random_forest``, ``gradient_boosting``: scikit-learn's regressors with their defaults (``random_state=0``) on
  every channel of the log but ROP (the USROP code's features: depth, WOB, torque, RPM, pressures, flow, mud
  density, hole diameter, hook load, TVD, gamma; cells missing in a window take the training median).
* ``bingham``: Bingham's law as the USROP code fits it, ROP = N K (W/D)^a, by least squares on the training samples
  (W in kkgf, D in mm, N in rpm: the paper's units).
* ``persistence``: the last training sample's ROP for the whole next window.

On a time-indexed log only the on-bottom drilling samples with a ROP are used, in time order.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from drill_env.io.log import DrillingLog

__all__ = [
    "INCREMENT",
    "MODELS",
    "RopBenchResult",
    "prepare",
    "train_while_drilling",
]

INCREMENT = 577  # the USROP paper's window: predict 577 samples, then move on by 577
MODELS = ("physics", "physics_all_past", "random_forest", "gradient_boosting", "bingham", "persistence")
KGF_N = 9.80665


@dataclass(frozen=True)
class WellData:
    """The samples of a well the models see, in drilling order."""

    name: str
    depth_m: np.ndarray
    rop_m_per_h: np.ndarray
    wob_n: np.ndarray  # on the log's bit
    rpm: np.ndarray  # [rev/min]
    diameter_in: np.ndarray
    features: np.ndarray  # (n, k) every channel but ROP
    feature_names: tuple[str, ...]
    notes: tuple[str, ...] = ()


@dataclass(frozen=True)
class RopBenchResult:
    """Per-model errors over all predictions, and per window."""

    well: str
    n_samples: int
    increment: int
    rows: list[dict[str, Any]]
    windows: list[dict[str, Any]]
    predictions: dict[str, np.ndarray] = field(default_factory=dict)
    truth: np.ndarray = field(default_factory=lambda: np.zeros(0))
    depth_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    notes: tuple[str, ...] = ()

    def best_regressor(self) -> dict[str, Any]:
        regs = [r for r in self.rows if r["model"] in ("random_forest", "gradient_boosting")]
        return min(regs, key=lambda r: r["mae_m_per_h"])


def prepare(log: DrillingLog, name: str = "") -> WellData:
    """The well's samples (module docstring): rows with a finite positive ROP, WOB and RPM, on bottom."""
    from drill_env.io.holesize import diameter_at

    src = name or log.source or "log"
    rop = log.get("rop")
    if rop is None or not np.any(np.isfinite(rop)):
        raise ValueError(f"{src}: benchmark-rop needs the log's rop channel (the truth the models predict)")
    for c in ("wob", "rpm"):
        if log.get(c) is None or not np.any(np.isfinite(log[c])):
            raise ValueError(
                f"{src}: benchmark-rop needs the {c} channel (the physics and Bingham models' input)"
            )
    depth = log.get("hole_depth")
    if depth is None:
        depth = log.get("bit_depth")
    if depth is None:
        raise ValueError(f"{src}: benchmark-rop needs a depth channel (hole_depth or bit_depth)")
    notes: list[str] = []
    keep = (
        np.isfinite(rop) & (rop > 0) & np.isfinite(log["wob"]) & np.isfinite(log["rpm"]) & np.isfinite(depth)
    )
    if log.index == "time":
        from drill_env.io.fallbacks import complete_for_rules
        from drill_env.io.rigrules import RigStateRules, classify_by_rules
        from drill_env.io.rigstate import RigState, rig_state

        codes = log.get("rig_state")
        if codes is not None and np.any(np.isfinite(codes)):
            states = rig_state(log, source="codes")
        else:
            full, _ = complete_for_rules(log, RigStateRules())
            states = classify_by_rules(full, RigStateRules())
        n0 = int(keep.sum())
        keep &= states == RigState.DRILLING
        notes.append(
            f"time-indexed log: {int(keep.sum())} on-bottom drilling samples of {n0} with a ROP, in time order"
        )
    idx = np.flatnonzero(keep)
    if idx.size < 2 * INCREMENT:
        raise ValueError(
            f"{src}: {idx.size} usable samples (ROP > 0, WOB, RPM, depth, on bottom); the train-while-drilling "
            f"protocol needs at least {2 * INCREMENT} (fit on {INCREMENT}, predict the next {INCREMENT})"
        )
    diam_in, how = diameter_at(np.asarray(depth), log.hole_sizes, log.get("hole_diameter"))
    if not how:
        from drill_env.io.holesize import IN_M
        from drill_env.params.lumped import BitParams

        diam_in = np.full(log.n_samples, 2 * BitParams().radius_m / IN_M)
        notes.append(
            "no hole size in the log or its mapping: the model's 8.5 in bit assumed for the physics model"
        )
    names = ["depth_m"]
    cols = [np.asarray(depth)]
    for c in log.channels:
        if c in ("rop", "hole_depth", "bit_depth", "rig_state"):
            continue
        names.append(c)
        cols.append(np.asarray(log[c]))
    for c in log.extra:
        names.append(c)
        cols.append(np.asarray(log[c]))
    X = np.column_stack(cols)[idx]
    usable = np.any(np.isfinite(X), axis=0)
    X = X[:, usable]
    names = [n for n, u in zip(names, usable, strict=True) if u]
    return WellData(
        name=src,
        depth_m=np.asarray(depth)[idx],
        rop_m_per_h=np.asarray(rop)[idx] * 3600.0,
        wob_n=np.asarray(log["wob"])[idx],
        rpm=np.asarray(log["rpm"])[idx] * 60.0 / (2.0 * math.pi),
        diameter_in=np.asarray(diam_in)[idx],
        features=X,
        feature_names=tuple(names),
        notes=tuple(notes),
    )


def _physics_predictor(window: int | None) -> Callable[[WellData, slice, slice], np.ndarray]:
    from drill_env.io.holesize import IN_M
    from drill_env.params.lumped import BitParams
    from drill_env.physics.bitrock import wear_flat_friction
    from drill_env.physics.formation import EPS_MAX_PA, EPS_MIN_PA

    b = BitParams()
    a = b.radius_m
    wf, _, _ = wear_flat_friction(b.contact_strength_pa, a, b.wear_flat_m, b.friction_mu, b.gamma)

    def law(d: WellData, s: slice) -> tuple[np.ndarray, np.ndarray]:
        w = d.wob_n[s] * a / (0.5 * d.diameter_in[s] * IN_M)  # the log's WOB on the model's bit
        om = d.rpm[s] * 2.0 * math.pi / 60.0
        return w, om

    def predict(d: WellData, train: slice, test: slice) -> np.ndarray:
        w, om = law(d, train)
        v = d.rop_m_per_h[train] / 3600.0
        ok = (w > wf) & (om > 0.5) & (v > 0)
        if window is not None:
            ok[: max(0, ok.size - window)] = False
        if not ok.any():  # no sample that cut rock in the window: the whole past
            ok = (w > wf) & (om > 0.5) & (v > 0)
        # V = x / eps with x = (W - W_f) Omega / (2 pi zeta a): the 1/eps that minimises the mean absolute ROP error
        # over the window is the x-weighted median of V / x (the benchmark's metric is the MAE)
        x = (w[ok] - wf) * om[ok] / (2.0 * math.pi * b.zeta * a)
        eps = (
            float(np.clip(1.0 / _weighted_median(v[ok] / x, x), EPS_MIN_PA, EPS_MAX_PA))
            if x.size
            else EPS_MAX_PA
        )
        w2, om2 = law(d, test)
        return np.maximum((w2 - wf) * om2 / (2.0 * math.pi * b.zeta * a * eps), 0.0) * 3600.0

    return predict


def _weighted_median(values: np.ndarray, weights: np.ndarray) -> float:
    """The value at which the cumulative weight first reaches half of the total."""
    order = np.argsort(values, kind="stable")
    c = np.cumsum(weights[order])
    return float(values[order][np.searchsorted(c, 0.5 * c[-1])])


def _bingham(d: WellData, train: slice, test: slice) -> np.ndarray:
    from scipy.optimize import least_squares

    def f(p: np.ndarray, w: np.ndarray, dia: np.ndarray, n: np.ndarray) -> np.ndarray:
        return n * p[0] * (w / dia) ** p[1]

    w = np.maximum(d.wob_n / (1000.0 * KGF_N), 0.0)  # kkgf, as the USROP code
    dia = d.diameter_in * 25.4  # mm
    y = d.rop_m_per_h[train]
    res = least_squares(lambda p: f(p, w[train], dia[train], d.rpm[train]) - y, np.ones(2))
    return f(res.x, w[test], dia[test], d.rpm[test])


def _sklearn(kind: str) -> Callable[[WellData, slice, slice], np.ndarray]:
    def predict(d: WellData, train: slice, test: slice) -> np.ndarray:
        try:
            from sklearn.ensemble import GradientBoostingRegressor, RandomForestRegressor
        except ModuleNotFoundError as exc:
            raise ModuleNotFoundError(
                "benchmark-rop's random_forest and gradient_boosting rows need scikit-learn: "
                'pip install -e ".[ml]" (or uv sync --extra ml); or --models physics,bingham,persistence',
                name="sklearn",
            ) from exc
        xtr, xte = d.features[train].copy(), d.features[test].copy()
        med = np.nanmedian(np.where(np.isfinite(xtr), xtr, np.nan), axis=0)
        med = np.where(np.isfinite(med), med, 0.0)
        for x in (xtr, xte):
            bad = ~np.isfinite(x)
            x[bad] = np.take(med, np.nonzero(bad)[1])
        reg = (
            RandomForestRegressor(random_state=0)
            if kind == "rf"
            else GradientBoostingRegressor(random_state=0)
        )
        reg.fit(xtr, d.rop_m_per_h[train])
        return np.asarray(reg.predict(xte), dtype=np.float64)

    return predict


def _persistence(d: WellData, train: slice, test: slice) -> np.ndarray:
    return np.full(test.stop - test.start, d.rop_m_per_h[train.stop - 1])


def _predictors(physics_window: int) -> dict[str, Callable[[WellData, slice, slice], np.ndarray]]:
    return {
        "physics": _physics_predictor(physics_window),
        "physics_all_past": _physics_predictor(None),
        "random_forest": _sklearn("rf"),
        "gradient_boosting": _sklearn("gb"),
        "bingham": _bingham,
        "persistence": _persistence,
    }


def train_while_drilling(
    data: WellData,
    *,
    models: Sequence[str] = MODELS,
    increment: int = INCREMENT,
    physics_window: int = INCREMENT,
    progress: Callable[[str], None] | None = None,
) -> RopBenchResult:
    """Run the protocol (module docstring) for ``models`` on one well.

    Raises:
        ValueError: an unknown model, ``increment`` outside [10, 100000], too few samples.
    """
    unknown = [m for m in models if m not in MODELS]
    if unknown:
        raise ValueError(f"benchmark-rop: unknown model(s) {unknown}; known: {', '.join(MODELS)}")
    if isinstance(increment, bool) or not isinstance(increment, int) or not 10 <= increment <= 100_000:
        raise ValueError(f"benchmark-rop: increment must be an integer in [10, 100000], got {increment!r}")
    if isinstance(physics_window, bool) or not isinstance(physics_window, int) or physics_window < 1:
        raise ValueError(f"benchmark-rop: physics_window must be a positive integer, got {physics_window!r}")
    n = data.rop_m_per_h.size
    if n < 2 * increment:
        raise ValueError(f"{data.name}: {n} samples; the protocol needs at least {2 * increment}")
    preds = _predictors(physics_window)
    out = {m: np.full(n, np.nan) for m in models}
    windows: list[dict[str, Any]] = []
    cpu = dict.fromkeys(models, 0.0)
    start = increment
    while start < n:
        train, test = slice(0, start), slice(start, min(start + increment, n))
        y = data.rop_m_per_h[test]
        row: dict[str, Any] = {
            "n_train": start,
            "from_m": float(data.depth_m[test][0]),
            "to_m": float(data.depth_m[test][-1]),
            "n_test": test.stop - test.start,
        }
        for m in models:
            t0 = time.process_time()
            p = preds[m](data, train, test)
            cpu[m] += time.process_time() - t0
            out[m][test] = p
            row[f"mae_{m}"] = float(np.mean(np.abs(p - y)))
        windows.append(row)
        if progress is not None:
            progress(f"{data.name}: trained on {start} samples, predicted to {row['to_m']:.1f} m")
        start += increment
    truth = data.rop_m_per_h
    pred_mask = np.zeros(n, bool)
    pred_mask[increment:] = True
    rows = []
    for m in models:
        err = out[m][pred_mask] - truth[pred_mask]
        pos = truth[pred_mask] > 0
        rows.append(
            {
                "model": m,
                "mae_m_per_h": float(np.mean(np.abs(err))),
                "mape_pct": float(100.0 * np.mean(np.abs(err[pos]) / truth[pred_mask][pos])),
                "n_predictions": int(pred_mask.sum()),
                "cpu_s": cpu[m],
            }
        )
    return RopBenchResult(
        well=data.name,
        n_samples=n,
        increment=increment,
        rows=rows,
        windows=windows,
        predictions=out,
        truth=truth,
        depth_m=data.depth_m,
        notes=data.notes,
    )
