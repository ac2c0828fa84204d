"""Tuning of the observers' free settings on training seeds (disjoint from the benchmark's seeds).

Run ``python -m drill_env.observer_bench.tuning [--out tuned.json]``; the values it prints are the ones frozen
in :mod:`drill_env.estimation.observers.tuned`.

Training set: the scenarios of :data:`TRAIN_SCENARIOS` (the five drilling regimes with the paper's sensor
noise; the sensor-artefact scenarios are held out entirely, to test how a nominal tuning carries over) for
seeds :data:`TRAIN_SEEDS` (the benchmark uses seeds from 0), each :data:`TRAIN_DURATION_S` long. Objective:
the mean over the training data sets of ROP RMSE (after the settling time) divided by the RMSE of the paper's
KF on the same data set. The ratio makes the easy steady-drilling runs count as much as the stick-slip and
tripping runs whose errors are a hundred times larger; the arithmetic mean of ratios (rather than the
geometric mean) keeps a filter from buying a near-zero error in steady drilling (which heavy smoothing gives,
the true ROP varying slowly there) with a twofold error when the bit leaves the bottom.

* KF (4-state, paper model): log10 of the four diagonal entries of Q by Nelder–Mead from the paper's Q; R is
  kept at the paper's R, which is also the true sensor noise of the training runs (scaling Q and R together
  leaves the estimate unchanged, so only Q is free).
* KF without the ΔL_dyn channel: log10 (q_ROP, q_MD) the same way, R = the paper's R11.
* moving average, Savitzky–Golay (window × order) and alpha–beta (τ): grid search;
* adaptive KF (memory τ, which covariances adapt) and particle filter (kernel bandwidth, ROP jumps or none): a
  short grid, with the tuned Q. The UKF has nothing of its own to tune (it uses the tuned Q).
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt
import scipy.optimize

from drill_env.atomicio import write_text
from drill_env.estimation.kalman import kf_run
from drill_env.estimation.observers import make_observer
from drill_env.estimation.observers.linear import NoDynKF
from drill_env.estimation.observers.model import scaled_model
from drill_env.estimation.rop_kf import PAPER_Q_DIAG, PAPER_R_DIAG, default_P0
from drill_env.observer_bench.scenarios import ScenarioData, simulate_scenario
from drill_env.units import M_PER_H

__all__ = ["TRAIN_SCENARIOS", "TRAIN_SEEDS", "training_set", "tune"]

TRAIN_SCENARIOS = ("steady", "formation_changes", "stick_slip", "bit_bounce", "tripping")
TRAIN_SEEDS = (1000, 1001, 1002, 1003)
TRAIN_DURATION_S = 120.0


def training_set(
    seeds: Sequence[int] = TRAIN_SEEDS, duration_s: float = TRAIN_DURATION_S
) -> list[ScenarioData]:
    """The training data sets (scenario × seed)."""
    return [simulate_scenario(s, seed, duration_s=duration_s) for s in TRAIN_SCENARIOS for seed in seeds]


def _rmse(rops: list[np.ndarray], data: list[ScenarioData]) -> np.ndarray:
    """ROP RMSE [m/h] of each data set after its settling time (non-finite → 1e6)."""
    out = []
    for r, d in zip(rops, data):
        m = d.scored
        e = float(np.sqrt(np.mean((r[m] - d.rop_true[m]) ** 2))) * M_PER_H
        out.append(e if np.isfinite(e) else 1e6)
    return np.array(out)


class _Objective:
    """Mean over the training data sets of ROP RMSE / the paper KF's ROP RMSE on the same data set."""

    def __init__(self, data: list[ScenarioData]) -> None:
        self.data = data
        self.ref = _rmse(_kf_rops(data, np.log10(PAPER_Q_DIAG)), data)

    def __call__(self, rops: list[np.ndarray]) -> float:
        return float(np.mean(_rmse(rops, self.data) / self.ref))


def _kf_rops(data: list[ScenarioData], logq: np.ndarray) -> list[np.ndarray]:
    ys = np.ascontiguousarray(np.stack([d.y for d in data]))  # same length and rate for all
    b = ys.shape[0]
    F, H, Q, R = scaled_model("tune", data[0].dt_s, 10.0 ** np.asarray(logq), PAPER_R_DIAG)
    xs, _, _, _ = kf_run(np.zeros((b, 4)), np.tile(default_P0(), (b, 1, 1)), F, Q, H, R, ys, False)
    return [xs[i, :, 0] for i in range(b)]


def _kf_objective(data: list[ScenarioData], J: _Objective) -> Callable[[np.ndarray], float]:
    return lambda logq: J(_kf_rops(data, logq))


def _nodyn_objective(data: list[ScenarioData], J: _Objective) -> Callable[[np.ndarray], float]:
    ys = np.ascontiguousarray(np.stack([d.y[:, :1] for d in data]))
    b = ys.shape[0]

    def f(logq: np.ndarray) -> float:
        kf = NoDynKF(data[0].dt_s, q=10.0 ** np.asarray(logq))  # its model, one batched compiled run
        P0 = np.tile(kf.P, (b, 1, 1))  # type: ignore[arg-type]
        xs, _, _, _ = kf_run(np.zeros((b, 2)), P0, kf.F, kf.Q, kf.H, kf.R, ys, False)
        return J([xs[i, :, 0] for i in range(b)])

    return f


LOG10_Q_BOUNDS = (-14.0, 2.0)  # search box of log10 q (per 0.01 s step)


def _nelder_mead(
    f: Callable[[np.ndarray], float], starts: Sequence[npt.ArrayLike]
) -> tuple[np.ndarray, float]:
    """Bounded Nelder–Mead from several starts (then a restart from the best); returns the best point."""
    lo, hi = LOG10_Q_BOUNDS
    best_x: np.ndarray | None = None
    best_f = math.inf
    for x0 in starts:
        x0 = np.clip(np.asarray(x0, float), lo, hi)
        res = scipy.optimize.minimize(
            f, x0, method="Nelder-Mead", bounds=[(lo, hi)] * x0.size,
            options={"xatol": 0.02, "fatol": 1e-4, "maxfev": 800},
        )  # fmt: skip
        if res.fun < best_f:
            best_x, best_f = res.x, float(res.fun)
    assert best_x is not None, "no start gave a finite objective"
    res = scipy.optimize.minimize(
        f,
        best_x,
        method="Nelder-Mead",
        bounds=[(lo, hi)] * best_x.size,
        options={"xatol": 0.01, "fatol": 1e-5},
    )
    if res.fun < best_f:
        best_x, best_f = res.x, float(res.fun)
    return best_x, best_f


def _observer_score(name: str, data: list[ScenarioData], J: _Objective, **kw: object) -> float:
    rops = []
    for d in data:
        obs = make_observer(name, d.dt_s, **kw)
        r = np.empty(d.y.shape[0])
        for k, row in enumerate(d.y):
            obs.step(row)
            r[k] = obs.rop_m_per_s
        rops.append(r)
    return J(rops)


def tune(
    seeds: Sequence[int] = TRAIN_SEEDS, duration_s: float = TRAIN_DURATION_S, progress: bool = True
) -> dict:
    """Tune all settings (module docstring); returns the values and the training scores (geometric-mean RMSE
    [m/h])."""
    say = print if progress else (lambda *a, **k: None)
    data = training_set(seeds, duration_s)
    out: dict = {
        "train_scenarios": TRAIN_SCENARIOS,
        "train_seeds": list(seeds),
        "train_duration_s": duration_s,
    }

    J = _Objective(data)
    out["kf_paper_rmse_m_per_h"] = dict(zip([f"{d.name}/{d.seed}" for d in data], J.ref.tolist()))
    f = _kf_objective(data, J)
    x0 = np.log10(PAPER_Q_DIAG)
    xq, fq = _nelder_mead(f, [x0, [-10.0, -8.0, -6.0, -10.0], [-12.0, -9.0, -3.0, -8.0]])
    out["kf_q_diag"] = [float(10.0**v) for v in xq]
    out["kf_tuned_score"] = fq
    say(f"KF: paper 1.000 -> tuned {fq:.3f}, Q = {out['kf_q_diag']}")

    g = _nodyn_objective(data, J)
    xn, fn = _nelder_mead(g, [np.log10(PAPER_Q_DIAG[:2]), [-11.0, -9.0]])
    out["no_dyn_q_diag"] = [float(10.0**v) for v in xn]
    out["no_dyn_paper_q_score"] = g(np.log10(PAPER_Q_DIAG[:2]))
    out["no_dyn_tuned_score"] = fn
    say(f"no-dyn KF: paper Q {out['no_dyn_paper_q_score']:.3f} -> {fn:.3f}, Q = {out['no_dyn_q_diag']}")

    def grid(name: str, key: str, values: Sequence, **fixed: object) -> None:
        scores: dict[str, float] = {}
        for v in values:
            kw = dict(v) if isinstance(v, dict) else {key: v}
            scores[json.dumps(kw)] = _observer_score(name, data, J, **fixed, **kw)
        best = min(scores, key=scores.__getitem__)
        out[name] = {"best": json.loads(best), "score": scores[best], "grid": scores}
        say(f"{name}: best {best} -> {scores[best]:.3f}")

    # the moving average keeps improving with longer windows on these runs (it differences two samples only,
    # so it needs a long window to beat the depth noise); the grid stops at 32 s, a lag of 16 s
    grid("moving_average", "window_s", (1.0, 2.0, 4.0, 6.0, 8.0, 12.0, 16.0, 24.0, 32.0))
    grid(
        "savgol",
        "",
        [{"window_s": w, "order": o} for o in (1, 2) for w in (2.0, 4.0, 8.0, 12.0, 16.0, 24.0, 32.0)],
    )
    grid("alpha_beta", "tau_s", (0.5, 1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0))
    q = out["kf_q_diag"]
    grid(
        "kf_adaptive",
        "",
        [
            {"tau_s": t, "q_floor": 0.1, "adapt": a}
            for a in ("qr", "q", "r")
            for t in (30.0, 100.0, 300.0, 1000.0, 3000.0)
        ],
        q=q,
    )
    grid(
        "pf",
        "",
        [
            {"kernel_h": h, "jump_prob": p, "jump_std_m_per_h": s}
            for h in (0.1, 0.3, 0.5)
            for p, s in ((0.0, 0.0), (1e-3, 50.0))
        ],
        q=q,
    )
    return out


def main(argv: Sequence[str] | None = None) -> int:  # pragma: no cover - a one-off script
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", default=None, help="write the results as JSON here")
    p.add_argument("--duration", type=float, default=TRAIN_DURATION_S)
    args = p.parse_args(argv)
    res = tune(duration_s=args.duration)
    text = json.dumps(res, indent=2)
    print(text)
    if args.out:
        write_text(args.out, text)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
