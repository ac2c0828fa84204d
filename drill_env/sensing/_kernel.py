"""Compiled inner loops of :class:`~drill_env.sensing.suite.SensorBank` (numba, ``cache=True``).

The random numbers are drawn beforehand, per env from its own generator (see ``suite.py``), and passed in as
``z`` (standard normals) and ``u`` (uniforms on [0, 1)). The kernel consumes them per env in a fixed order:

* ``u``: first one per base sample for the logger gap (if enabled), then channel by channel, one per reading of
  each channel that has an event (gap start, dropout, hold);
* ``z``: channel by channel, in sample order: at each reading the noise normal (if ``noise_std > 0``), then at
  each drift knot the drift normal (if ``drift_std_per_sqrt_s > 0``).

So the draws of env b depend only on the configuration, env b's sample counter and S, never on B.

Drift: the random walk is exact at knots every ``n_knot`` base samples (about 1 s, a multiple of the reading
period; see ``suite.py``) and linearly interpolated between them (the Brownian-bridge mean). The state keeps the
knot values on either side, ``drift_prev`` and ``drift_next``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

# columns of the float parameter table fpar[C, N_FPAR]
(F_NOISE, F_BIAS, F_DRIFT, F_QUANTUM, F_P_DROP, F_P_HOLD, F_P_START, F_LOG_CONT, F_LOWER, F_UPPER,
 F_HYST) = range(11)  # fmt: skip
N_FPAR = 11
# columns of the int parameter table ipar[C, N_IPAR]
I_DELAY, I_PERIOD, I_KNOT, I_HOLD_BETWEEN, I_HAS_NOISE, I_HAS_DRIFT, I_HAS_EVENT, I_SURFACE = range(8)
N_IPAR = 8

_MAX_GAP = 2.0**62  # [samples] cap on a drawn gap length (avoids int overflow for u → 1)


@njit(cache=True)
def _gap_length(w: float, log_cont: float) -> int:
    """Geometric length ≥ 1 from a uniform w on [0, 1): P(n > m) = exp(m · log_cont), log_cont = log(1 − q)."""
    if log_cont >= 0.0:
        return 1
    n = 1.0 + math.floor(math.log1p(-w) / log_cont)
    if n > _MAX_GAP:
        n = _MAX_GAP
    return int(n)


@njit(cache=True)
def count_draws(
    k: np.ndarray, n_s: int, ipar: np.ndarray, logger: bool, nz: np.ndarray, nu: np.ndarray
) -> None:
    """Numbers of normals ``nz[b]`` and uniforms ``nu[b]`` env b consumes in the next ``n_s`` samples."""
    n_env = k.shape[0]
    n_c = ipar.shape[0]
    for b in range(n_env):
        k0 = k[b]
        k1 = k0 + n_s
        a = 0
        e = n_s if logger else 0
        for c in range(n_c):
            per = ipar[c, I_PERIOD]
            n_read = k1 // per - k0 // per
            if ipar[c, I_HAS_NOISE] != 0:
                a += n_read
            if ipar[c, I_HAS_DRIFT] != 0:
                kn = ipar[c, I_KNOT]
                a += k1 // kn - k0 // kn
            if ipar[c, I_HAS_EVENT] != 0:
                e += n_read
        nz[b] = a
        nu[b] = e


# ------------------------------------------------------------------------------------------------------------
# Sample by sample: one base sample of every channel at a time, so that the rig can act on a reading as soon as
# it is taken (the compiled control loop calls :func:`sense_sample` at each sensor instant). Draws of a step are
# laid out as the module docstring says: the logger-gap uniforms first, then channel by channel; per-channel
# cursors ``cz``/``cu`` (B, C) point into ``z``/``u``. (Before the rig sensed in the loop, a channel-by-channel
# kernel did the same; the golden env outputs pin that the two agree bit for bit.)
# ------------------------------------------------------------------------------------------------------------


class SensorArrays(NamedTuple):
    """Everything :func:`sense_sample` reads and writes for one control step (arrays of the bank)."""

    fpar: np.ndarray  # (C, N_FPAR)
    ipar: np.ndarray  # (C, N_IPAR)
    z: np.ndarray  # (B, NZ) standard normals of this step
    u: np.ndarray  # (B, NU) uniforms of this step
    cz: np.ndarray  # (B, C) cursor into z per channel (advanced)
    cu: np.ndarray  # (B, C) cursor into u per channel (advanced)
    lmask: np.ndarray  # (B, S) logger gap per sample of this step
    logger_gaps: bool  # the logger-gap model is on
    k: np.ndarray  # (B,) base samples since reset at the start of the step
    scale: np.ndarray  # (B,)
    drift_prev: np.ndarray  # (B, C)
    drift_next: np.ndarray  # (B, C)
    offset: np.ndarray  # (B, C)
    reg: np.ndarray  # (B, C) last reported value
    gap: np.ndarray  # (B, C)
    buf: np.ndarray  # (B, C, D)
    play: np.ndarray  # (B, C) position of the backlash element (hysteresis)


@njit(cache=True)
def begin_step(k, n_s, ipar, lg_p_start, lg_log_cont, u, lg_gap, cz, cu, lmask):  # type: ignore[no-untyped-def]
    """Cursors of every channel's draws for the next ``n_s`` samples and the logger-gap mask (which consumes
    the first ``n_s`` uniforms of each env)."""
    n_env = k.shape[0]
    n_c = ipar.shape[0]
    for b in range(n_env):
        k0 = k[b]
        k1 = k0 + n_s
        iz = 0
        iu = 0
        if lg_p_start > 0.0:
            r = lg_gap[b]
            for s in range(n_s):
                w = u[b, s]
                if r > 0:
                    lmask[b, s] = True
                    r -= 1
                elif w < lg_p_start:
                    lmask[b, s] = True
                    r = _gap_length(w / lg_p_start, lg_log_cont) - 1
                else:
                    lmask[b, s] = False
            lg_gap[b] = r
            iu = n_s
        else:
            for s in range(n_s):
                lmask[b, s] = False
        for c in range(n_c):
            cz[b, c] = iz
            cu[b, c] = iu
            per = ipar[c, I_PERIOD]
            n_read = k1 // per - k0 // per
            if ipar[c, I_HAS_NOISE] != 0:
                iz += n_read
            if ipar[c, I_HAS_DRIFT] != 0:
                kn = ipar[c, I_KNOT]
                iz += k1 // kn - k0 // kn
            if ipar[c, I_HAS_EVENT] != 0:
                iu += n_read


@njit(cache=True, inline="always")
def sense_sample(sa, b, s, true_row, out_row):  # type: ignore[no-untyped-def]
    """Sense base sample ``s`` of this step of env ``b``: ``true_row`` (C,) → ``out_row`` (C,), NaN if missing."""
    fpar, ipar, z, u = sa.fpar, sa.ipar, sa.z, sa.u
    g = sa.k[b] + 1 + s  # global index of this sample (1 = the first after reset)
    sc = sa.scale[b]
    for c in range(ipar.shape[0]):
        sig = fpar[c, F_NOISE] * sc
        bias = fpar[c, F_BIAS] + sa.offset[b, c]
        q = fpar[c, F_QUANTUM]
        inv_q = 1.0 / q if q > 0.0 else 0.0
        lo = fpar[c, F_LOWER]
        hi = fpar[c, F_UPPER]
        dly = ipar[c, I_DELAY]
        per = ipar[c, I_PERIOD]
        has_noise = ipar[c, I_HAS_NOISE] != 0
        has_drift = ipar[c, I_HAS_DRIFT] != 0
        has_event = ipar[c, I_HAS_EVENT] != 0
        logger = ipar[c, I_SURFACE] != 0
        hyst = fpar[c, F_HYST]
        if (
            per == 1
            and dly == 0
            and hyst == 0.0
            and not (has_drift or has_event or (logger and sa.logger_gaps))
        ):
            x = true_row[c] + bias
            if has_noise:
                x += sig * z[b, sa.cz[b, c]]
                sa.cz[b, c] += 1
            if q > 0.0:
                x = math.floor(x * inv_q + 0.5) * q
            if x < lo:
                x = lo
            elif x > hi:
                x = hi
            out_row[c] = x
            sa.reg[b, c] = x
            continue
        if dly > 0:
            slot = g % dly
            tv = sa.buf[b, c, slot]
            sa.buf[b, c, slot] = true_row[c]
        else:
            tv = true_row[c]
        if hyst > 0.0:  # backlash: the element moves only when the value leaves the band around it
            pl = min(max(sa.play[b, c], tv - 0.5 * hyst), tv + 0.5 * hyst)
            sa.play[b, c] = pl
            tv = pl
        reading = g % per == 0
        n_knot = ipar[c, I_KNOT]
        knot_phase = g % n_knot
        missing = False
        if sa.gap[b, c] > 0:
            missing = True
            sa.gap[b, c] -= 1
        if logger and sa.lmask[b, s]:
            missing = True
        if not reading:
            if missing or ipar[c, I_HOLD_BETWEEN] == 0:
                out_row[c] = np.nan
            else:
                out_row[c] = sa.reg[b, c]
            continue
        x = tv + bias
        if has_noise:
            x += sig * z[b, sa.cz[b, c]]
            sa.cz[b, c] += 1
        if has_drift:
            d0, d1 = sa.drift_prev[b, c], sa.drift_next[b, c]
            if knot_phase == 0:  # a knot (always a reading: n_knot is a multiple of per)
                d0 = d1
                d1 = d1 + fpar[c, F_DRIFT] * sc * z[b, sa.cz[b, c]]
                sa.cz[b, c] += 1
                x += d0
            else:
                x += d0 + (d1 - d0) * (knot_phase * (1.0 / n_knot))
            sa.drift_prev[b, c], sa.drift_next[b, c] = d0, d1
        if q > 0.0:
            x = math.floor(x * inv_q + 0.5) * q
        if x < lo:
            x = lo
        elif x > hi:
            x = hi
        stale = False
        if has_event:
            w = u[b, sa.cu[b, c]]
            sa.cu[b, c] += 1
            if not missing:
                p_start = fpar[c, F_P_START]
                if w < p_start:
                    missing = True
                    sa.gap[b, c] = _gap_length(w / p_start, fpar[c, F_LOG_CONT]) - 1
                else:
                    v = (w - p_start) * (1.0 / (1.0 - p_start) if p_start < 1.0 else 0.0)
                    p_drop = fpar[c, F_P_DROP]
                    if v < p_drop:
                        missing = True
                    elif v < p_drop + fpar[c, F_P_HOLD]:
                        stale = True
        if missing:
            out_row[c] = np.nan
        elif stale:
            out_row[c] = sa.reg[b, c]
        else:
            sa.reg[b, c] = x
            out_row[c] = x


@njit(cache=True)
def sense_samples(sa, true, out):  # type: ignore[no-untyped-def]
    """All samples of all envs of one step, sample by sample."""
    for b in range(true.shape[0]):
        for s in range(true.shape[1]):
            sense_sample(sa, b, s, true[b, s], out[b, s])
