"""The economic objective against the one it replaced, at named constant setpoints (no gymnasium).

``python -m drill_env.envs.economics --results docs/results/economics.json`` runs each setpoint for one whole
episode of the default scenario per seed and scores it twice:

* ``before``: ``reward_mode="cost_per_metre"`` as it was until issue 19, recomputed from the same episode — the
  per-step vibration, torque and bounce penalties plus −(Bourgoyne's eq. 1.16 at the end)/100, which charged no
  stall and a round trip only to a worn-out bit (``info["cost_per_metre_usd"]`` still reports that equation);
* ``after``: the return of today's ``reward_mode="cost_per_metre"``, −(the bit run's cost per metre)/100
  (:class:`~drill_env.envs.config.DrillingEconomics`).

The physics does not depend on the reward, so one episode in each mode on the same seed is the same episode.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

import numpy as np

from drill_env.envs.batch import BatchDrillingSim
from drill_env.envs.config import DrillingEnvConfig, get_scenario
from drill_env.envs.spaces import applied_setpoints

SETPOINTS = ((150.0, 40.0, "stalls the string"), (10.0, 40.0, "barely cuts (idles)"),
             (122.0, 160.0, "the rate map's best constant"))  # fmt: skip
SEEDS = (0, 1)


def _episodes(reward_mode: str, setpoints: Sequence[tuple[float, float]], seeds: Sequence[int]) -> dict:
    """Per (setpoint, seed) env: the return, the summed penalty terms, the last info's cost per metre (old and
    new), the footage and whether the string stalled; one batched simulation of the default scenario."""
    cfg = DrillingEnvConfig(reward_mode=reward_mode)
    n = len(setpoints) * len(seeds)
    sim = BatchDrillingSim(cfg, n)
    sim.reset(np.arange(n), [np.random.default_rng(s) for _ in setpoints for s in seeds], cfg.scenario)
    wob, rpm = applied_setpoints(
        np.repeat([w * 1e3 for w, _ in setpoints], len(seeds)),
        np.repeat([r for _, r in setpoints], len(seeds)),
        cfg,
    )  # as the env applies them
    keys = ("return", "penalties", "cpm_legacy", "cpm", "metres", "stalled", "episode_s")
    acc = {k: np.zeros(n) for k in keys}
    alive = np.ones(n, dtype=bool)
    for _ in range(int(round(get_scenario(cfg.scenario).duration_s / cfg.control_period_s))):
        r = sim.step(wob, rpm)
        i = r.info
        a = alive.astype(float)
        acc["return"] += a * r.reward
        acc["penalties"] += a * (i["reward_vibration"] + i["reward_torque"] + i["reward_bounce"])
        acc["metres"] += a * i["rop_true_m_per_h"] * cfg.control_period_s / 3600.0
        acc["stalled"] = np.maximum(acc["stalled"], a * i["torque_trip"])
        for k, key in (("cpm_legacy", "cost_per_metre_usd"), ("cpm", "drilling_cost_per_metre_usd"),
                       ("episode_s", "time_s")):  # fmt: skip
            acc[k] = np.where(alive, i[key], acc[k])
        alive &= ~(r.terminated | r.truncated)
        if not alive.any():
            break
    return {k: v.reshape(len(setpoints), len(seeds)) for k, v in acc.items()}


NAMED_SETPOINTS: tuple[tuple[float, float], ...] = tuple((sp[0], sp[1]) for sp in SETPOINTS)


def compare(setpoints: Sequence[tuple[float, float]] = NAMED_SETPOINTS,
            seeds: Sequence[int] = SEEDS) -> dict[str, np.ndarray]:  # fmt: skip
    """``before`` and ``after`` scores (setpoints × seeds) and the episodes' facts (module docstring)."""
    old = _episodes("rop", setpoints, seeds)  # the penalties as they were (they are 0 in today's mode)
    new = _episodes("cost_per_metre", setpoints, seeds)
    before = old["penalties"] - old["cpm_legacy"] / DrillingEnvConfig().economics.cost_scale_usd_per_m
    return {"before": before, "after": new["return"], "cpm": new["cpm"], "metres": new["metres"],
            "stalled": new["stalled"], "episode_s": new["episode_s"]}  # fmt: skip


def publish(path: str, command: str) -> None:
    from drill_env.published import record, table

    c = compare()
    rows = []
    for j, (w, r, what) in enumerate(SETPOINTS):
        for k, s in enumerate(SEEDS):
            rows.append([f"{w:g} kN / {r:g} rpm", what, s, c["episode_s"][j, k], c["metres"][j, k],
                         "yes" if c["stalled"][j, k] else "no", c["before"][j, k], c["after"][j, k],
                         c["cpm"][j, k]])  # fmt: skip
    cols = ["setpoint", "what it does", "seed", "episode [s]", "metres", "stalled", "score before",
            "score after", "cost per metre [USD/m]"]  # fmt: skip
    record(path, name="economics", command=command, method="deterministic",
           tables={"named": table(cols, rows, [None, None, None, ".0f", ".1f", None, ".2f", ".2f", ",.0f"])})  # fmt: skip


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m drill_env.envs.economics", description=__doc__.split("\n")[0])
    p.add_argument("--results", default=None, help="write the table as a drill_env.published result file")
    args = p.parse_args(argv)
    c = compare()
    for j, (w, r, what) in enumerate(SETPOINTS):
        print(
            f"{w:g} kN / {r:g} rpm ({what}): before {np.round(c['before'][j], 2)}, after {np.round(c['after'][j], 2)}"
        )
    if args.results:
        publish(args.results, "python -m drill_env.envs.economics --results " + args.results)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
