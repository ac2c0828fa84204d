"""``drill-env benchmark-rop LOG --mapping M --out DIR``: ROP models by the USROP train-while-drilling protocol."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

_DESCRIPTION = """\
Rank ROP models on a real well by the USROP paper's "train while drilling" protocol (Tunkiel, Sui & Wiktorski
2021): fit on the first N samples, predict the next 577, move on by 577 (N starts at 577). Models: physics (the
env's RGD drilling law, eps calibrated on the last 577 past samples, from WOB, RPM and bit size), physics_all_past,
random_forest and gradient_boosting (scikit-learn, every channel but ROP; the `ml` extra), bingham (ROP = N K
(W/D)^a) and persistence (the last ROP). Writes DIR/rop_models.csv (model, mae_m_per_h, mape_pct, n_predictions),
DIR/rop_windows.csv (the MAE of each model per window), DIR/rop_models.png and DIR/summary.json."""

COLUMNS = ("model", "mae_m_per_h", "mape_pct", "n_predictions")


def _figure(path: Path, res: Any) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from drill_env.atomicio import atomic_open

    rows = sorted(res.rows, key=lambda r: r["mae_m_per_h"])
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11.5, 4.6), gridspec_kw={"width_ratios": [1, 1.6]})
    names = [r["model"] for r in rows]
    colors = {m: f"C{i}" for i, m in enumerate(sorted(names))}
    a1.barh(names[::-1], [r["mae_m_per_h"] for r in rows][::-1], color=[colors[m] for m in names[::-1]])
    for y, r in enumerate(rows[::-1]):
        a1.text(r["mae_m_per_h"], y, f" {r['mae_m_per_h']:.1f}", va="center", fontsize=8)
    a1.set_xlabel("MAE over all predictions [m/h]")
    a1.set_xlim(0, 1.25 * max(r["mae_m_per_h"] for r in rows))
    a1.set_title(f"{res.well}: {rows[0]['n_predictions']} predictions", fontsize=10)
    mid = np.array([0.5 * (w["from_m"] + w["to_m"]) for w in res.windows])
    for m in names:
        a2.plot(mid, [w[f"mae_{m}"] for w in res.windows], "-o", ms=3, lw=1, color=colors[m], label=m)
    a2.set_xlabel("measured depth of the predicted window [m]")
    a2.set_ylabel("MAE of the window [m/h]")
    a2.set_title(f"train while drilling: fit on the past, predict the next {res.increment}", fontsize=10)
    a2.grid(alpha=0.3)
    a2.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    with atomic_open(path, "wb") as fh:
        fig.savefig(fh, format="png", dpi=110)
    plt.close(fig)
    return path


def _run(args: argparse.Namespace) -> int:
    from drill_env.cliargs import comma_list, make_output_dir
    from drill_env.io.loader import load_log
    from drill_env.replay.writers import write_rows
    from drill_env.ropbench.bench import MODELS, prepare, train_while_drilling

    models = MODELS if args.models is None else tuple(comma_list(args.models) or ())
    out = make_output_dir(args.out)
    log = load_log(args.log, args.mapping)
    data = prepare(log, Path(args.log).name)
    res = train_while_drilling(
        data, models=models, increment=args.increment, physics_window=args.physics_window,
        progress=None if args.quiet else (lambda s: print(f"  {s}")),
    )  # fmt: skip
    write_rows(out / "rop_models.csv", COLUMNS, res.rows)
    wcols = ["n_train", "from_m", "to_m", "n_test"] + [f"mae_{m}" for m in models]
    write_rows(out / "rop_windows.csv", wcols, res.windows)
    best = res.best_regressor() if any(m in models for m in ("random_forest", "gradient_boosting")) else None
    phys = next((r for r in res.rows if r["model"] == "physics"), None)
    summary: dict[str, Any] = {
        "log": str(args.log),
        "mapping": str(args.mapping or ""),
        "n_samples": res.n_samples,
        "increment": res.increment,
        "physics_window": args.physics_window,
        "features": list(data.feature_names),
        "rows": res.rows,
        "physics_to_best_regressor": (
            phys["mae_m_per_h"] / best["mae_m_per_h"] if phys is not None and best is not None else None
        ),
        "notes": list(res.notes),
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n")
    if not args.no_figure:
        _figure(out / "rop_models.png", res)
    if args.results:
        from drill_env.published import record, table

        cmd = (
            f"drill-env benchmark-rop {Path(args.log).name} --mapping {args.mapping} --out DIR "
            f"--results {args.results}"
        )
        rows = [(r["model"], r["mae_m_per_h"], r["mape_pct"], r["n_predictions"]) for r in res.rows]
        import numpy as np

        pred = np.zeros(res.n_samples, bool)
        pred[res.increment :] = True
        z = pred & (data.rpm < 5.0)
        vals: dict[str, Any] = {
            "n_predictions": res.rows[0]["n_predictions"],
            "n_predicted_below_5rpm": int(z.sum()),
            "physics_to_best_regressor": summary["physics_to_best_regressor"],
            "best_regressor": best["model"] if best else "",
        }
        if "physics" in res.predictions:
            e = np.abs(res.predictions["physics"] - res.truth)
            vals["physics_error_share_below_5rpm_pct"] = float(100.0 * e[z].sum() / e[pred].sum())
        record(args.results, name=Path(args.results).stem, command=cmd, method="deterministic", values=vals,
               formats={"physics_to_best_regressor": ".2f", "physics_error_share_below_5rpm_pct": ".0f"},
               tables={"rop_models": table(COLUMNS, rows, (None, ".2f", ".1f", ".0f"))})  # fmt: skip
    for r in sorted(res.rows, key=lambda r: r["mae_m_per_h"]):
        print(
            f"  {r['model']:18s} MAE {r['mae_m_per_h']:6.2f} m/h  MAPE {r['mape_pct']:6.1f} %  ({r['n_predictions']})"
        )
    if summary["physics_to_best_regressor"] is not None:
        print(f"  physics / best regressor ({best['model']}) MAE: {summary['physics_to_best_regressor']:.2f}")  # type: ignore[index]
    print(
        f"written to {out}: rop_models.csv, rop_windows.csv, summary.json"
        + ("" if args.no_figure else ", rop_models.png")
    )
    return 0


def add_cli(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "benchmark-rop",
        help="ROP models on a real well by the USROP train-while-drilling protocol (physics vs regressors)",
        description=_DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("log", help="the data file (CSV + mapping, WITSML, LAS; depth- or time-indexed)")
    p.add_argument("--mapping", default=None, help="mapping TOML or shipped name (e.g. usrop)")
    p.add_argument("--out", required=True, help="output directory (created if absent)")
    p.add_argument("--models", default=None, help="comma-separated subset of the models (default: all)")
    p.add_argument("--increment", type=int, default=577, help="samples predicted per window (default 577)")
    p.add_argument(
        "--physics-window",
        type=int,
        default=577,
        help="past samples the physics model's eps is fitted on (577)",
    )
    p.add_argument("--results", default=None, help="also write a drill_env.published result file (JSON)")
    p.add_argument("--no-figure", action="store_true", help="do not draw rop_models.png")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=_run)
