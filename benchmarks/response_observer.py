"""The model-based observer ``response_rls`` against ``kf_paper`` in the env (issue 18 item 3).

``python benchmarks/response_observer.py [--seeds 3] [--duration 600] [--workers 2] [--results
docs/results/response_observer.json]`` runs the closed-loop benchmark's cells
(:mod:`drill_env.observer_bench.closed_loop`, seeds from 300000, no oracle) on ``rig_1hz``, ``telemetry`` and
``heave`` with ``constant_best`` (open loop: the trajectory does not depend on the observer, so the ROP RMSE
compares the observers on the same signals) and ``rop_seeker`` (closed loop: the controller steers on the
estimate). Per scenario: the ROP RMSE of each observer under ``constant_best`` and under ``rop_seeker``, and the
footage rate under ``rop_seeker``. Deterministic (seeded); ``tests/estimation/test_response.py`` recomputes one
cell.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

SCENARIOS = ("rig_1hz", "telemetry", "heave")
CONTROLLERS = ("constant_best", "rop_seeker")
OBSERVERS = ("kf_paper", "response_rls")
SEED_BASE = 300_000


def cells(n_seeds: int, duration_s: float) -> list:
    """The cells of the comparison (the truth-fed run included, as the benchmark adds it)."""
    from drill_env.observer_bench.closed_loop import make_cells

    seeds = list(range(SEED_BASE, SEED_BASE + n_seeds))
    return make_cells(list(SCENARIOS), list(CONTROLLERS), list(OBSERVERS), seeds, duration_s, reference=False)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3, help="number of seeds (default 3)")
    ap.add_argument("--duration", type=float, default=600.0, help="episode length [s] (default 600)")
    ap.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    ap.add_argument("--results", default=None, metavar="FILE.json", help="write the published table (JSON)")
    args = ap.parse_args(argv)
    from drill_env.observer_bench.closed_loop import run_closed_loop

    rows = run_closed_loop(cells(args.seeds, args.duration), workers=args.workers)

    def mean(s: str, c: str, o: str, key: str) -> float:
        return float(
            np.mean([r[key] for r in rows if (r["scenario"], r["controller"], r["observer"]) == (s, c, o)])
        )

    table_rows, wins = [], 0
    for s in SCENARIOS:
        ol = {o: mean(s, "constant_best", o, "rop_rmse_m_per_h") for o in OBSERVERS}
        cl = {o: mean(s, "rop_seeker", o, "rop_rmse_m_per_h") for o in OBSERVERS}
        fr = {o: mean(s, "rop_seeker", o, "footage_rate_m_per_h") for o in OBSERVERS}
        wins += ol["response_rls"] < ol["kf_paper"]
        table_rows.append([s, ol["kf_paper"], ol["response_rls"], cl["kf_paper"], cl["response_rls"], fr["kf_paper"],
                           fr["response_rls"]])  # fmt: skip
        print(f"{s:10s} open-loop RMSE kf_paper {ol['kf_paper']:6.1f}  response_rls {ol['response_rls']:6.1f} m/h; "
              f"rop_seeker RMSE {cl['kf_paper']:6.1f} / {cl['response_rls']:6.1f}, footage {fr['kf_paper']:6.1f} / "
              f"{fr['response_rls']:6.1f} m/h")  # fmt: skip
    if args.results:
        from drill_env.published import record, table

        record(
            args.results,
            name="response_observer",
            command=(
                f"python benchmarks/response_observer.py --seeds {args.seeds} --duration {args.duration:g} "
                f"--workers {args.workers} --results {args.results}"
            ),
            method="deterministic",
            values={"n_seeds": args.seeds, "duration_s": args.duration, "open_loop_wins": wins},
            formats={"n_seeds": ".0f", "duration_s": ".0f", "open_loop_wins": ".0f"},
            tables={
                "rmse": table(
                    ["scenario", "kf_paper RMSE, constant_best [m/h]", "response_rls RMSE, constant_best [m/h]",
                     "kf_paper RMSE, rop_seeker [m/h]", "response_rls RMSE, rop_seeker [m/h]",
                     "kf_paper footage, rop_seeker [m/h]", "response_rls footage, rop_seeker [m/h]"],
                    table_rows, [None, ".1f", ".1f", ".1f", ".1f", ".1f", ".1f"],
                ),
                "runs": table(
                    ["scenario", "controller", "observer", "seed", "ROP RMSE [m/h]", "footage [m/h]"],
                    [[r["scenario"], r["controller"], r["observer"], r["seed"], r["rop_rmse_m_per_h"],
                      r["footage_rate_m_per_h"]] for r in rows],
                    [None, None, None, None, ".3f", ".3f"],
                ),
            },
        )  # fmt: skip
        print(f"wrote {args.results}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
