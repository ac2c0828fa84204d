"""The baselines in the deviated well: footage over 900 s with the torque guard read from the config (issue 18).

``python benchmarks/deviated_baselines.py [--seeds 0 1 2] [--results docs/results/deviated_baselines.json]``
runs ``constant_best``, ``rop_seeker`` and ``extremum_seeking`` in ``drill_env/RopControlDeviated-v0`` (the
4 km J-well, distributed string, driller's torque limit 30 kN·m) for :data:`DURATION_S` per seed, with every limit
read from the config (the torque guard from the torque limits, the stick-slip threshold, the tracking margin and the
seekers' WOB step / stick-slip penalty from the string's wall friction: ``agents.base.guards_for``), and the two
seekers once more with only the torque guard from the config (the stick-slip threshold 1.0 kN·m, tracking margin
12 kN, WOB step 8 kN and ES penalty threshold 0.5 kN·m of the lumped rig), and with all of those fixed (the
15 kN·m torque guard too: before issue 18). Per
controller: metres drilled (true bit depth), the ratio to ``constant_best``'s on the same seeds, the fraction of
steps in stick-slip (severity > 0.5, as ``training.evaluate``) and the mean true WOB. Deterministic (seeded);
``tests/agents/test_deviated_baselines.py`` recomputes one seed.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

ENV_ID = "drill_env/RopControlDeviated-v0"
DURATION_S = 900.0  # [s]
SSI_THRESHOLD = 0.5  # [-] stick-slip severity counted as stick-slip time (training.evaluate's)
CONTROLLERS = ("constant_best", "rop_seeker", "extremum_seeking")
#: the lumped rig's thresholds (before issue 18 item 7): guards and the seekers' own
_LUMPED_GUARDS = {"stick_slip_std_knm": 1.0, "tracking_margin_kn": 12.0}
_LUMPED_AGENT = {"rop_seeker": {"wob_step_kn": 8.0}, "extremum_seeking": {"penalty_threshold": 0.5}}
#: (row label, controller, DrillerGuards fields or None, agent kwargs): every limit from the config, then before
VARIANTS: tuple[tuple[str, str, dict[str, float] | None, dict[str, float]], ...] = (
    ("constant_best", "constant_best", None, {}),
    ("rop_seeker", "rop_seeker", None, {}),
    ("extremum_seeking", "extremum_seeking", None, {}),
    *(
        (f"{c}, lumped-rig thresholds (before item 7)", c, _LUMPED_GUARDS, _LUMPED_AGENT[c])
        for c in ("rop_seeker", "extremum_seeking")
    ),
    *(
        (
            f"{c}, fixed 15 kN·m guard (before)",
            c,
            {**_LUMPED_GUARDS, "torque_guard_knm": 15.0},
            _LUMPED_AGENT[c],
        )
        for c in ("rop_seeker", "extremum_seeking")
    ),
)


def episode(
    controller: str, seed: int, guards: dict[str, float] | None = None, params: dict[str, float] | None = None
) -> dict[str, float]:
    """One episode of ``controller`` (with ``DrillerGuards(**guards)`` and ``params`` when given) in the deviated
    well: metres, stick-slip time fraction, mean true WOB [kN], the torque guard used [kN·m] (NaN for a controller
    without guards)."""
    import gymnasium as gym

    import agents
    import drill_env  # noqa: F401  (registers the env ids)
    from agents.base import DrillerGuards

    env = gym.make(ENV_ID)
    cfg = env.unwrapped.config
    kw: dict[str, Any] = dict(params or {})
    if guards is not None:
        kw["guards"] = DrillerGuards(**guards)
    agent = agents.make_baseline(controller, config=cfg, **kw)
    obs, _ = env.reset(seed=seed)
    dt = cfg.control_period_s
    metres = ss = wob = 0.0
    steps = 0
    for k in range(int(round(DURATION_S / dt))):
        action, _ = agent.predict(obs[None], episode_start=np.array([k == 0]), deterministic=True)
        obs, _, term, trunc, info = env.step(action[0])
        metres += float(info["rop_true_m_per_h"]) * dt / 3600.0
        ss += float(info["stick_slip_index"] > SSI_THRESHOLD)
        wob += float(info["wob_true_kn"])
        steps += 1
        if term or trunc:
            break
    env.close()
    guard = getattr(getattr(agent, "guards", None), "torque_guard_knm", None)
    return {
        "metres": metres,
        "stick_slip_frac": ss / steps,
        "mean_wob_kn": wob / steps,
        "torque_guard_knm": float("nan") if guard is None else float(guard),
    }


def measure(seeds: Sequence[int]) -> tuple[list[list[Any]], list[list[Any]]]:
    """(summary rows, per-seed rows) over ``seeds``."""
    runs: list[list[Any]] = []
    per: dict[str, list[dict[str, float]]] = {}
    for label, ctrl, guard, params in VARIANTS:
        for s in seeds:
            r = episode(ctrl, int(s), guard, params)
            per.setdefault(label, []).append(r)
            runs.append([label, int(s), r["metres"], r["stick_slip_frac"], r["mean_wob_kn"]])
            print(
                f"  {label:52s} seed {s}: {r['metres']:6.2f} m, stick-slip {100 * r['stick_slip_frac']:4.1f} %"
            )
    ref = float(np.mean([r["metres"] for r in per["constant_best"]]))
    rows = []
    for label, *_ in VARIANTS:
        rs = per[label]
        m = float(np.mean([r["metres"] for r in rs]))
        guard = rs[0]["torque_guard_knm"]
        rows.append(
            [
                label,
                None if not np.isfinite(guard) else guard,
                m,
                m / ref,
                100.0 * float(np.mean([r["stick_slip_frac"] for r in rs])),
                float(np.mean([r["mean_wob_kn"] for r in rs])),
            ]
        )
    return rows, runs


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="env seeds (default 0 1 2)")
    ap.add_argument("--results", default=None, metavar="FILE.json", help="write the published tables (JSON)")
    args = ap.parse_args(argv)
    rows, runs = measure(args.seeds)
    for r in rows:
        print(f"{r[0]:52s} {r[2]:6.2f} m  x{r[3]:.2f} of constant_best  stick-slip {r[4]:4.1f} %")
    if args.results:
        from drill_env.published import record, table

        seeds = " ".join(str(s) for s in args.seeds)
        seekers = [r for r in rows[1:3]]
        record(
            args.results,
            name="deviated_baselines",
            command=f"python benchmarks/deviated_baselines.py --seeds {seeds} --results {args.results}",
            method="deterministic",
            values={
                "duration_s": DURATION_S,
                "n_seeds": len(args.seeds),
                "constant_best_m": rows[0][2],
                "min_seeker_ratio": min(r[3] for r in seekers),
            },
            formats={
                "duration_s": ".0f",
                "n_seeds": ".0f",
                "constant_best_m": ".1f",
                "min_seeker_ratio": ".2f",
            },
            tables={
                "footage": table(
                    [
                        "controller",
                        "torque guard [kN·m]",
                        "metres in 900 s",
                        "× constant_best",
                        "stick-slip [%]",
                        "mean true WOB [kN]",
                    ],
                    rows,
                    [None, ".0f", ".1f", ".2f", ".0f", ".0f"],
                ),
                "runs": table(
                    ["controller", "seed", "metres", "stick-slip fraction", "mean true WOB [kN]"],
                    runs,
                    [None, None, ".3f", ".3f", ".1f"],
                ),
            },
        )
        print(f"wrote {args.results}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
