"""The drillers' ROP / dysfunction map: constant WOB × RPM setpoints over a grid on one scenario.

Every grid point (and seed) is one env of a single :class:`~drill_env.envs.batch.BatchDrillingSim`, held at
its setpoint for a whole episode. Scores per point, averaged over seeds:

* ``footage_rate_m_per_h`` — metres drilled / scenario duration: the mean true ROP over the episode window,
  counting nothing after the bit is pulled (worn out) or the string stalls (torque trip). This is what the
  episode return rewards, so its argmax is the best constant setpoint;
* ``rop_on_bottom_m_per_h`` — mean true ROP while the episode lasted;
* ``stick_slip_index`` — mean stick-slip severity (ω_max − ω_min)/(2 ω_mean) of the bit;
* ``terminated_fraction`` and ``mean_episode_s``; of the terminations, ``tripped_fraction`` (the string stalled:
  step-mean torque over the trip limit) and ``worn_fraction`` (bit pulled worn out).
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.atomicio import atomic_open, savefig, write_text
from drill_env.envs.batch import BatchDrillingSim
from drill_env.envs.config import DrillingEnvConfig, get_scenario


@dataclass(frozen=True)
class RateMap:
    wob_kn: np.ndarray  # (nw,)
    rpm: np.ndarray  # (nr,)
    footage_rate_m_per_h: np.ndarray  # (nw, nr)
    rop_on_bottom_m_per_h: np.ndarray
    stick_slip_index: np.ndarray
    terminated_fraction: np.ndarray
    mean_episode_s: np.ndarray
    scenario: str
    seeds: tuple[int, ...]
    tripped_fraction: np.ndarray | None = None  # (nw, nr) seeds that ended by a torque trip (stalled string)
    worn_fraction: np.ndarray | None = None  # (nw, nr) seeds that ended with the bit worn out

    def best(self) -> dict[str, Any]:
        i, j = np.unravel_index(int(np.argmax(self.footage_rate_m_per_h)), self.footage_rate_m_per_h.shape)
        nw, nr = self.footage_rate_m_per_h.shape
        return {
            "wob_kn": float(self.wob_kn[i]),
            "rpm": float(self.rpm[j]),
            "footage_rate_m_per_h": float(self.footage_rate_m_per_h[i, j]),
            "stick_slip_index": float(self.stick_slip_index[i, j]),
            "at_corner": bool(i in (0, nw - 1) and j in (0, nr - 1)),
            "on_edge": bool(i in (0, nw - 1) or j in (0, nr - 1)),
        }


def compute_map(
    config: DrillingEnvConfig | None = None,
    *,
    n_wob: int = 11,
    n_rpm: int = 9,
    seeds: tuple[int, ...] = (0, 1),
    scenario: str | None = None,
    progress: bool = True,
    ray: str | None = None,
) -> RateMap:
    """Run the grid (``n_wob`` × ``n_rpm`` setpoints spanning the config's ranges, for each seed).

    ``ray`` (``"local"`` or a cluster address) simulates each WOB row as a Ray task
    (:func:`drill_env.parallel.run_cells`); every env keeps its generator ``default_rng([seed, point])``, so the
    map equals the serial one.
    """
    cfg = config if config is not None else DrillingEnvConfig()
    if n_wob < 2 or n_rpm < 2:
        raise ValueError(f"n_wob and n_rpm must be >= 2, got {n_wob}, {n_rpm}")
    if not seeds:
        raise ValueError("seeds must hold at least one seed")
    sc = get_scenario(scenario if scenario is not None else cfg.scenario)
    wob = np.linspace(*cfg.rig.wob_range_n, n_wob)
    rpm = np.linspace(*cfg.rig.rpm_range, n_rpm)
    ww, rr = np.meshgrid(wob, rpm, indexing="ij")
    n_pts = ww.size
    n = n_pts * len(seeds)
    wob_t = np.tile(ww.ravel(), len(seeds))
    rpm_t = np.tile(rr.ravel(), len(seeds))
    keys = [(s, k) for s in seeds for k in range(n_pts)]
    if ray is None:
        r = _simulate((cfg, sc, wob_t, rpm_t, keys, progress))
    else:
        from drill_env.parallel import run_cells

        row_of_env = np.tile(np.repeat(np.arange(n_wob), n_rpm), len(seeds))  # env e = (seed, wob i, rpm j)
        rows = [np.flatnonzero(row_of_env == i) for i in range(n_wob)]
        cells = [(cfg, sc, wob_t[ix], rpm_t[ix], [keys[j] for j in ix], False) for ix in rows]
        parts = run_cells(_simulate, cells, ray_address=ray)
        r = {k: np.empty(n, dtype=v.dtype) for k, v in parts[0].items()}
        for ix, part in zip(rows, parts):
            for k, v in part.items():
                r[k][ix] = v
    depth, ssi, steps, tripped, worn, alive = (
        r[k] for k in ("depth", "ssi", "steps", "tripped", "worn", "alive")
    )

    def grid(a: np.ndarray) -> np.ndarray:
        return a.reshape(len(seeds), n_wob, n_rpm).mean(axis=0)

    dur_h = sc.duration_s / 3600.0
    ep_h = np.maximum(steps, 1) * cfg.control_period_s / 3600.0
    return RateMap(
        wob_kn=wob / 1e3,
        rpm=rpm,
        footage_rate_m_per_h=grid(depth / dur_h),
        rop_on_bottom_m_per_h=grid(depth / ep_h),
        stick_slip_index=grid(ssi / np.maximum(steps, 1)),
        terminated_fraction=grid((~alive).astype(float)),
        mean_episode_s=grid(steps * cfg.control_period_s),
        scenario=sc.name,
        seeds=tuple(seeds),
        tripped_fraction=grid(tripped.astype(float)),
        worn_fraction=grid(worn.astype(float)),
    )


def _simulate(cell: tuple) -> dict[str, np.ndarray]:
    """Hold env e at (wob_t[e], rpm_t[e]) for a whole episode, generator ``default_rng(keys[e])``; per-env sums."""
    cfg, sc, wob_t, rpm_t, keys, progress = cell
    n = len(keys)
    sim = BatchDrillingSim(cfg, n)
    rngs = [np.random.default_rng([s, k]) for s, k in keys]
    sim.reset(np.arange(n), rngs, sc)
    n_steps = round(sc.duration_s / cfg.control_period_s)
    alive = np.ones(n, dtype=bool)
    depth = np.zeros(n)
    ssi = np.zeros(n)
    steps = np.zeros(n)
    tripped = np.zeros(n, dtype=bool)
    worn = np.zeros(n, dtype=bool)
    it: Any = range(n_steps)
    if progress:
        from tqdm.auto import tqdm

        it = tqdm(it, desc=f"map {sc.name}", unit="step")
    for _ in it:
        r = sim.step(wob_t, rpm_t)
        info = r.info
        depth += np.where(alive, info["rop_true_m_per_h"], 0.0) * cfg.control_period_s / 3600.0
        ssi += np.where(alive, info["stick_slip_index"], 0.0)
        steps += alive
        tripped |= alive & r.terminated & (np.asarray(info["torque_trip"]) > 0.5)
        worn |= alive & r.terminated & (np.asarray(info["worn_out"]) > 0.5)
        alive &= ~r.terminated
        if not alive.any():
            break
    return {"depth": depth, "ssi": ssi, "steps": steps, "tripped": tripped, "worn": worn, "alive": alive}


def write_map(m: RateMap, out_dir: str | Path) -> dict[str, Any]:
    """Write ``rate_map.png``, ``rate_map.csv`` and ``rate_map.json`` (with the optimum) into ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with atomic_open(out / "rate_map.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["wob_kn", "rpm", "footage_rate_m_per_h", "rop_on_bottom_m_per_h", "stick_slip_index",
                    "terminated_fraction", "mean_episode_s", "tripped_fraction", "worn_fraction"])  # fmt: skip
        for i, wk in enumerate(m.wob_kn):
            for j, rp in enumerate(m.rpm):
                w.writerow([f"{wk:.3f}", f"{rp:.3f}", f"{m.footage_rate_m_per_h[i, j]:.4f}",
                            f"{m.rop_on_bottom_m_per_h[i, j]:.4f}", f"{m.stick_slip_index[i, j]:.4f}",
                            f"{m.terminated_fraction[i, j]:.3f}", f"{m.mean_episode_s[i, j]:.1f}",
                            _frac(m.tripped_fraction, i, j), _frac(m.worn_fraction, i, j)])  # fmt: skip
    best = m.best()
    summary = {"scenario": m.scenario, "seeds": list(m.seeds), "best_constant_setpoint": best}
    write_text(out / "rate_map.json", json.dumps(summary, indent=2))
    _figure(m, best, out / "rate_map.png")
    return summary


def _frac(a: np.ndarray | None, i: int, j: int) -> str:
    return "" if a is None else f"{a[i, j]:.3f}"


def _figure(m: RateMap, best: dict[str, Any], path: Path) -> None:
    """Footage rate and stick-slip heat maps; cells where the string stalled (torque trip) are crossed, cells
    where the bit wore out before the end are ringed, so a slow cell and a stalled one look different."""
    from drill_env.render.figures import plt_close, plt_figure

    ww, rr = np.meshgrid(m.wob_kn, m.rpm, indexing="ij")
    fig, axes = plt_figure(1, 2, figsize=(14, 5.6))
    for ax, data, title, cbar, cmap in (
        (axes[0, 0], m.footage_rate_m_per_h, "footage rate: metres drilled per hour of episode",
         "footage rate [m/h]", "viridis"),
        (axes[0, 1], m.stick_slip_index, "stick-slip severity of the bit", "(ω_max − ω_min) / (2 ω_mean) [−]",
         "magma_r"),
    ):  # fmt: skip
        im = ax.pcolormesh(m.rpm, m.wob_kn, data, shading="nearest", cmap=cmap)
        fig.colorbar(im, ax=ax, label=cbar)
        handles = []
        if m.tripped_fraction is not None:
            k = m.tripped_fraction > 0
            handles.append(ax.scatter(rr[k], ww[k], marker="x", s=46, c="red", linewidths=1.6,
                                      label="string stalled (torque trip) in ≥ 1 seed"))  # fmt: skip
        if m.worn_fraction is not None:
            k = m.worn_fraction > 0
            handles.append(ax.scatter(rr[k], ww[k], marker="o", s=60, facecolors="none", edgecolors="deepskyblue",
                                      linewidths=1.6, label="bit worn out before the end in ≥ 1 seed"))  # fmt: skip
        (star,) = ax.plot(best["rpm"], best["wob_kn"], "w*", ms=15, mec="k", ls="none",
                          label=f"best: {best['wob_kn']:.0f} kN, {best['rpm']:.0f} rpm, "
                          f"{best['footage_rate_m_per_h']:.0f} m/h")  # fmt: skip
        ax.set(xlabel="RPM setpoint [rpm]", ylabel="WOB setpoint [kN]", title=title)
        ax.set_facecolor("0.85")
        handles.append(star)
    fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=9, frameon=False)
    fig.suptitle(
        f"Constant WOB and RPM held for a whole episode: scenario '{m.scenario}', mean of seeds {list(m.seeds)}"
    )
    fig.tight_layout(rect=(0.0, 0.07, 1.0, 1.0))
    savefig(fig, path, dpi=110)
    plt_close(fig)
