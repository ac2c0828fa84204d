"""Observer leaderboard on real drilling logs (issue 13): every causal observer replayed on each log.

Truth is the depth progress of the log itself: hole depth (else the measured bit depth) over the on-bottom
segments of at least ``min_segment_s``, as found by :func:`drill_env.replay.replay_log` (the same rig-state
detection, measurements y = [MD̃, ΔL_dyn] of eqs. 35 and 22, and gating for every observer). Per observer and
log:

* ``mae_m_per_h`` / ``bias_m_per_h``: duration-weighted mean |error| and mean error of the segment-mean ROP
  against the segment's depth-progress ROP; ``median_rel_err``: median of |error| / progress over segments
  progressing faster than 0.5 m/h;
* ``corr_60s``: Pearson correlation, pooled over the segments, of the 60-s averages of the estimate and of the
  depth-progress rate (depth change over each 60-s bin);
* ``lag_s``: the shift of the estimate (0..300 s) that maximises that correlation on the per-sample series
  (the progress rate as a centred 60-s difference), a measure of how late the observer follows ROP changes;
* ``runtime_s``: wall time of the replay.

Offline observers (the RTS smoother) are left out: the leaderboard ranks what can run on the rig. Outputs:
``leaderboard_real.csv`` / ``.md``, ``segments_real.csv``, ``summary_real.json`` and ``leaderboard_real.png``.

Not wired into the command line here: ``drill-env benchmark-observers --real [LOG…] --out DIR`` should call
:func:`benchmark_real` (see :func:`add_real_arguments` and :func:`run_real`).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.atomicio import write_text
from drill_env.cliargs import comma_list
from drill_env.io import DrillingLog, load_log
from drill_env.replay import replay_log
from drill_env.replay.diagnose import EmptyReplayError
from drill_env.replay.writers import write_json, write_rows
from drill_env.units import M_PER_H

__all__ = [
    "LEADERBOARD_COLUMNS",
    "SHIPPED_LOGS",
    "add_real_arguments",
    "benchmark_real",
    "causal_observers",
    "log_metrics",
    "run_real",
]

#: The shared real logs with a drilling interval, as (path relative to the data folder, mapping).
SHIPPED_LOGS: tuple[tuple[str, str], ...] = (
    ("volve_f9a/F-9A_time_30s.csv", "volve_f9a_time_30s"),
    ("pdc_sample1/SampleData1.csv", "pdc_sample1"),
)
LEADERBOARD_COLUMNS = (
    "rank",
    "observer",
    "log",
    "n_segments",
    "duration_s",
    "mae_m_per_h",
    "bias_m_per_h",
    "median_rel_err",
    "corr_60s",
    "lag_s",
    "runtime_s",
    "reason",
)
SEGMENT_COLUMNS = (
    "observer",
    "log",
    "segment",
    "start_s",
    "duration_s",
    "truth_m_per_h",
    "est_m_per_h",
    "err_m_per_h",
)
BIN_S = 60.0  # [s]
MAX_LAG_S = 300.0  # [s]


def causal_observers() -> list[str]:
    """``"kf"`` and every registry observer and installed entry point of ``drill_env.observers`` that can run
    causally (not ``offline``)."""
    from drill_env.estimation.observers.registry import available_observers, resolve_observer

    return ["kf", *(n for n in available_observers() if not resolve_observer(n).offline)]


def _label(name: str) -> str:
    """The row label of an observer name: ``kf`` itself, else the entry's (``module:Class`` -> its name)."""
    from drill_env.estimation.observers.registry import resolve_observer

    return name if name == "kf" else resolve_observer(name).label


def _truth_depth(log: DrillingLog, md: np.ndarray) -> np.ndarray:
    hd = log.get("hole_depth")
    return np.asarray(hd, dtype=np.float64) if hd is not None and np.any(np.isfinite(hd)) else md


def _interp(t: np.ndarray, v: np.ndarray, at: np.ndarray) -> np.ndarray:
    ok = np.isfinite(v)
    if ok.sum() < 2:
        return np.full(at.shape, np.nan)
    return np.interp(at, t[ok], v[ok], left=np.nan, right=np.nan)


def _corr(a: np.ndarray, b: np.ndarray) -> float:
    ok = np.isfinite(a) & np.isfinite(b)
    if ok.sum() < 3 or np.std(a[ok]) == 0.0 or np.std(b[ok]) == 0.0:
        return float("nan")
    return float(np.corrcoef(a[ok], b[ok])[0, 1])


def log_metrics(
    log: DrillingLog, cols: dict[str, np.ndarray], rows: Sequence[Mapping[str, Any]], min_segment_s: float
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Leaderboard metrics of one replay (module docstring) and the per-segment rows."""
    t = cols["time_s"]
    est = cols["rop_est_m_per_h"]
    depth = _truth_depth(log, cols["md_measured_m"])
    seg = cols["segment"]
    dt = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    long = [r for r in rows if r["duration_s"] >= min_segment_s and np.isfinite(r["rop_hole_depth_m_per_h"])]
    segs = []
    bins_est, bins_true, ser_est, ser_true = [], [], [], []
    for r in long:
        k = r["segment"]
        idx = np.flatnonzero(seg == k)
        ts, es, ds = t[idx], est[idx], depth[idx]
        segs.append(
            {
                "segment": k,
                "start_s": r["start_s"],
                "duration_s": r["duration_s"],
                "truth_m_per_h": r["rop_hole_depth_m_per_h"],
                "est_m_per_h": r["rop_est_mean_m_per_h"],
                "err_m_per_h": r["rop_est_mean_m_per_h"] - r["rop_hole_depth_m_per_h"],
            }
        )
        edges = np.arange(ts[0], ts[-1] + 1e-9, BIN_S)
        if edges.size >= 3:
            dz = np.diff(_interp(ts, ds, edges))
            bins_true.append(dz / BIN_S * M_PER_H)
            which = np.clip(np.searchsorted(edges, ts, side="right") - 1, 0, edges.size - 2)
            sums = np.bincount(which, np.where(np.isfinite(es), es, 0.0), minlength=edges.size - 1)
            cnt = np.bincount(which, np.isfinite(es).astype(float), minlength=edges.size - 1)
            with np.errstate(invalid="ignore", divide="ignore"):
                bins_est.append(np.where(cnt > 0, sums / cnt, np.nan))
        half = 0.5 * BIN_S
        rate = (_interp(ts, ds, ts + half) - _interp(ts, ds, ts - half)) / BIN_S * M_PER_H
        ser_true.append(rate)
        ser_est.append(es)
    out: dict[str, Any] = {
        "n_segments": len(segs),
        "duration_s": float(sum(s["duration_s"] for s in segs)),
        "reason": "",
    }
    reason = ""
    if not segs:
        longest = max((float(r["duration_s"]) for r in rows), default=0.0)
        reason = (
            f"no on-bottom segment of at least {min_segment_s:g} s with depth progress (longest {longest:.0f} s; "
            "--min-segment)"
        )
    elif all(abs(s["truth_m_per_h"]) < 1e-9 for s in segs):
        reason = "no depth progress in any scored segment (a frozen depth channel?): nothing to score against"
    if reason:
        out.update(
            mae_m_per_h=np.nan, bias_m_per_h=np.nan, median_rel_err=np.nan, corr_60s=np.nan, lag_s=np.nan,
            reason=reason,
        )  # fmt: skip
        return out, []
    w = np.array([s["duration_s"] for s in segs])
    err = np.array([s["err_m_per_h"] for s in segs])
    truth = np.array([s["truth_m_per_h"] for s in segs])
    ok = np.isfinite(err)
    out["mae_m_per_h"] = float(np.sum(w[ok] * np.abs(err[ok])) / w[ok].sum()) if ok.any() else np.nan
    out["bias_m_per_h"] = float(np.sum(w[ok] * err[ok]) / w[ok].sum()) if ok.any() else np.nan
    pos = ok & (truth > 0.5)
    out["median_rel_err"] = float(np.median(np.abs(err[pos]) / truth[pos])) if pos.any() else np.nan
    out["corr_60s"] = _corr(np.concatenate(bins_est), np.concatenate(bins_true)) if bins_est else np.nan
    best, lag = -np.inf, np.nan
    for k in range(int(MAX_LAG_S / dt) + 1):
        a = np.concatenate([e[k:] for e in ser_est])
        b = np.concatenate(
            [x[: max(x.size - k, 0)] for x in ser_true]
        )  # a segment shorter than the lag: empty
        c = _corr(a, b)
        if np.isfinite(c) and c > best:
            best, lag = c, k * dt
    out["lag_s"] = float(lag)
    return out, segs


def benchmark_real(
    logs: Sequence[tuple[str | Path, str | None]],
    out_dir: str | Path,
    *,
    observers: Sequence[str] | None = None,
    min_segment_s: float = 600.0,
    figure: bool = True,
    progress: bool = False,
) -> dict[str, Any]:
    """Replay every observer on every log and rank them (module docstring).

    Args:
        logs: (data file, mapping or None) pairs.
        out_dir: output folder (created).
        observers: names (default :func:`causal_observers`): ``kf``, registry names, ``module:Class`` or entry
            points; rows use the entry's name.
        min_segment_s: on-bottom segments at least this long are scored. # [s]
        figure: draw ``leaderboard_real.png``.
        progress: print one line per replay.

    Returns:
        ``{"leaderboard": rows ranked by MAE within each log, "segments": per-segment rows, "files": ...}``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    names = list(observers) if observers is not None else causal_observers()
    labels = {n: _label(n) for n in names}  # unknown names fail here, before any replay
    board: list[dict[str, Any]] = []
    seg_rows: list[dict[str, Any]] = []
    for path, mapping in logs:
        log = load_log(path, mapping)
        lname = Path(str(path)).name
        if log.index == "depth":
            raise ValueError(
                f"{lname}: a depth-indexed log (no clock): the observers estimate ROP from depth against time, and "
                "its only time axis is rebuilt from its own ROP, so the ranking would be circular; rank ROP models "
                "on it with `drill-env benchmark-rop`"
            )
        for name in names:
            scored = _score(log, lname, name, labels[name], observers is not None, min_segment_s)
            if scored is None:
                continue
            m, segs = scored
            board.append(m)
            seg_rows += [{"observer": labels[name], "log": lname, **s} for s in segs]
            if progress:
                print(
                    f"  {lname:28s} {labels[name]:20s} MAE {m['mae_m_per_h']:.2f} m/h  {m['runtime_s']:.1f} s"
                )
    _rank(board)
    return _write_real(out, board, seg_rows, min_segment_s, figure)


def _score(
    log: DrillingLog, lname: str, name: str, label: str, chosen: bool, min_segment_s: float
) -> tuple[dict[str, Any], list[dict[str, Any]]] | None:
    """One observer replayed on one log: its leaderboard row and its segments (a log with nothing on bottom: a
    row without score saying why); None when the observer cannot serve the log and was not ``chosen`` by name
    (left out, saying so)."""
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        try:
            res = replay_log(log, tmp, observer=name, figure=False, compare_min_s=min_segment_s)
        except EmptyReplayError as exc:  # nothing on bottom (a frozen log, no drilling): not scored
            res = None
            why = str(exc).split(" (outputs written to")[0]
        except ValueError as exc:  # by default, an observer the log cannot serve is left out, saying so
            if chosen or "needs the measurement field" not in str(exc):
                raise
            print(f"  {lname:28s} {label:20s} left out: {exc}")
            return None
    if res is None:
        m: dict[str, Any] = {"n_segments": 0, "duration_s": 0.0, "reason": why}
        m.update({k: np.nan for k in ("mae_m_per_h", "bias_m_per_h", "median_rel_err", "corr_60s", "lag_s")})
        segs: list[dict[str, Any]] = []
    else:
        m, segs = log_metrics(log, dict(res.columns), res.segments, min_segment_s)
    m.update(observer=label, log=lname, runtime_s=time.perf_counter() - t0)
    return m, segs


def _rank(board: list[dict[str, Any]]) -> None:
    """``rank`` by MAE within each log (a row without score: None, its reason says why); ``board`` sorted by log
    and rank."""
    for lname in dict.fromkeys(r["log"] for r in board):
        ranked = sorted(
            (r for r in board if r["log"] == lname), key=lambda r: np.nan_to_num(r["mae_m_per_h"], nan=np.inf)
        )
        for i, r in enumerate(ranked, 1):
            r["rank"] = i if np.isfinite(r["mae_m_per_h"]) else None
    board.sort(key=lambda r: (r["log"], r["rank"] if r["rank"] is not None else 10**9))


def _write_real(
    out: Path,
    board: list[dict[str, Any]],
    seg_rows: list[dict[str, Any]],
    min_segment_s: float,
    figure: bool,
) -> dict[str, Any]:
    """The leaderboard, segments and summary files (and the figure) in ``out``; returns :func:`benchmark_real`'s
    result."""
    files = {
        "leaderboard_csv": out / "leaderboard_real.csv",
        "leaderboard_md": out / "leaderboard_real.md",
        "segments_csv": out / "segments_real.csv",
        "summary_json": out / "summary_real.json",
    }
    write_rows(files["leaderboard_csv"], LEADERBOARD_COLUMNS, board)
    write_rows(files["segments_csv"], SEGMENT_COLUMNS, seg_rows)
    write_text(files["leaderboard_md"], _markdown(board, min_segment_s))
    if figure:
        files["figure_png"] = _figure(out / "leaderboard_real.png", board)
    result = {"leaderboard": board, "segments": seg_rows, "min_segment_s": min_segment_s, "files": files}
    write_json(files["summary_json"], {k: v for k, v in result.items() if k != "segments"})
    return result


def _fmt(v: Any, spec: str) -> str:
    return "–" if isinstance(v, float) and not np.isfinite(v) else format(v, spec)


def _markdown(board: Sequence[dict[str, Any]], min_segment_s: float) -> str:
    lines = [
        f"Observers on real logs: segment-mean ROP against depth progress over on-bottom segments >= "
        f"{min_segment_s:g} s (duration-weighted).",
        "",
        "| log | rank | observer | segments | MAE [m/h] | bias [m/h] | median rel. err | corr 60 s | lag [s] |",
        "|---|---:|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in board:
        lines.append(
            f"| {r['log']} | {r['rank'] if r['rank'] is not None else '–'} | {r['observer']} | {r['n_segments']} | {_fmt(r['mae_m_per_h'], '.2f')} | "
            f"{_fmt(r['bias_m_per_h'], '+.2f')} | {_fmt(r['median_rel_err'], '.3f')} | "
            f"{_fmt(r['corr_60s'], '.3f')} | {_fmt(r['lag_s'], '.0f')} |"
        )
    return "\n".join(lines) + "\n"


def _figure(path: Path, board: Sequence[dict[str, Any]]) -> Path:
    from drill_env.render.figures import plt_close, plt_figure

    logs = list(dict.fromkeys(r["log"] for r in board))
    obs = list(dict.fromkeys(r["observer"] for r in board))
    fig, ax = plt_figure(1, 2, figsize=(12, 0.35 * len(obs) + 2), constrained_layout=True)
    h = 0.8 / max(len(logs), 1)
    for j, lname in enumerate(logs):
        by = {r["observer"]: r for r in board if r["log"] == lname}
        y = np.arange(len(obs)) + j * h
        ax[0, 0].barh(y, [by[o]["mae_m_per_h"] if o in by else np.nan for o in obs], h, label=lname)
        ax[0, 1].barh(y, [by[o]["corr_60s"] if o in by else np.nan for o in obs], h, label=lname)
    for a, title in ((ax[0, 0], "MAE of segment-mean ROP [m/h]"), (ax[0, 1], "correlation of 60-s averages")):
        a.set_yticks(np.arange(len(obs)) + 0.4 - h / 2, obs)
        a.invert_yaxis()
        a.set_title(title)
        a.legend(fontsize=8)
    fig.savefig(path, dpi=110)
    plt_close(fig)
    return path


def add_real_arguments(p: argparse.ArgumentParser) -> None:
    """``--real [LOG …]`` (each ``LOG`` or ``LOG::MAPPING``) and ``--min-segment``, for ``benchmark-observers``."""
    p.add_argument(
        "--real",
        nargs="*",
        default=None,
        metavar="LOG[::MAPPING]",
        help="rank the observers on real logs instead (default: the shared Volve CSV and SPE sample)",
    )
    p.add_argument("--min-segment", type=float, default=600.0, help="shortest scored on-bottom segment [s]")


def run_real(args: argparse.Namespace) -> int:
    """Body of ``benchmark-observers --real``: the logs given, else the shared ones."""
    from drill_env.io import shared_data_dir

    logs: list[tuple[str | Path, str | None]] = []
    for item in args.real or []:
        path, _, mapping = str(item).partition("::")
        logs.append((path, mapping or None))
    if not logs:
        d = shared_data_dir()
        if d is None:
            raise ValueError("benchmark-observers --real: give LOG files (no shared data folder found)")
        logs = [(d / rel, m) for rel, m in SHIPPED_LOGS]
    names = comma_list(getattr(args, "observers", None))
    res = benchmark_real(logs, args.out, observers=names, min_segment_s=args.min_segment, progress=True)
    for r in res["leaderboard"]:
        if r["rank"] is not None and r["rank"] <= 3:
            print(f"  {r['log']:28s} #{r['rank']} {r['observer']:20s} MAE {r['mae_m_per_h']:.2f} m/h")
    for lname in dict.fromkeys(r["log"] for r in res["leaderboard"]):
        un = [r for r in res["leaderboard"] if r["log"] == lname and r["rank"] is None]
        if un and len(un) == sum(1 for r in res["leaderboard"] if r["log"] == lname):
            print(f"  {lname:28s} not ranked: {un[0].get('reason', 'no score')}", file=sys.stderr)
    print(f"real-log leaderboard written to {args.out}")
    return 0
