"""The default estimator's fast path: :func:`~drill_env.envs.step.measure_step`, the paper's KF (eqs. 41–47,
compiled) and :func:`~drill_env.envs.step.finish_step` in one call (one dispatch instead of four; the same
functions, the same numbers), serial or over numba's threads: two kernels from one factory."""

from __future__ import annotations

import numba as nb
import numpy as np

from drill_env.envs.estimator import kf_rows
from drill_env.envs.step import finish_step, measure_step
from drill_env.estimation.rop_kf import rop_kf_run

__all__ = ["POST_STEPS", "post_step_paper_kf", "post_step_paper_kf_parallel"]


@nb.njit(cache=True)
def _post_chunk(settings, state, meas, kf_x, kf_P, y, layers, obs, out):
    """Measurement, KF and the rest for the envs of these views (rows of the batch)."""
    cfg = settings[0]
    measure_step(settings, state, meas, y)
    rop_kf_run(kf_x, kf_P, cfg.loop.sample_dt, cfg.kf_q, cfg.kf_r, y, np.empty((0, 0, 4)), False)
    kf_rows(kf_x, kf_P, state)
    finish_step(settings, state, meas, y, layers, obs, out)


def _make_post_step(parallel: bool):
    @nb.njit(cache=True, parallel=parallel)
    def post_step_paper_kf(settings, state, meas, kf_x, kf_P, y, layers, obs, out, n_chunks):
        """Measurement, the paper's KF and the rest for every env in place, the envs in ``n_chunks`` contiguous
        chunks, each one call on views of its rows (envs are independent: any chunking gives the same numbers,
        bit for bit), over numba's threads when ``parallel``.

        An exception inside a numba parallel loop is dropped silently (the chunk just stops), so each chunk marks
        its end and a chunk that did not finish raises the KF's error here (its only failure: S not positive
        definite)."""
        if parallel:  # read here so that the variants' cache keys differ (numba keys a closure by its cells)
            pass
        n = state.shape[0]
        done = np.zeros(n_chunks, dtype=np.bool_)
        for c in nb.prange(n_chunks):
            lo, hi = c * n // n_chunks, (c + 1) * n // n_chunks
            _post_chunk(settings, state[lo:hi], meas[lo:hi], kf_x[lo:hi], kf_P[lo:hi], y[lo:hi], layers[lo:hi],
                        obs[lo:hi], out[lo:hi])  # fmt: skip
            done[c] = True
        for c in range(n_chunks):
            if not done[c]:
                raise ValueError(
                    "Kalman update: innovation covariance S = C P Cᵀ + R is not positive definite "
                    "(in a chunk of envs stepped on a thread; num_threads=1 raises it where it happens)"
                )

    return post_step_paper_kf


POST_STEPS = {par: _make_post_step(par) for par in (False, True)}
post_step_paper_kf = POST_STEPS[False]
post_step_paper_kf_parallel = POST_STEPS[True]
