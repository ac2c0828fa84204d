"""Compiled inner loops of :class:`~drill_env.sensing.suite.SensorBank` (numba, ``cache=True``).

The random numbers are drawn beforehand, per env from its own generator (see ``suite.py``), and passed in as
``z`` (standard normals) and ``u`` (uniforms on [0, 1)). The kernel consumes them per env in a fixed order:

* ``u``: first one per base sample for the logger gap (if enabled), then channel by channel, one per reading of
  each channel that has an event (gap start, dropout, hold);
* ``z``: channel by channel, in sample order: at each reading the noise normal (if ``noise_std > 0``), then at
  each drift knot the drift normal (if ``drift_std_per_sqrt_s > 0``).

So the draws of env b depend only on the configuration, env b's sample counter and S, never on B.

The draws are made in compiled code (:func:`draw_env`) straight from each env's ``numpy.random.Generator``: its bit
generator's C interface (state and ``next_uint64``/``next_double`` function pointers, ``bit_generator.ctypes``) is
called through numba's port of NumPy's ziggurat (``numba.np.random.distributions``), so the numbers are NumPy's own,
bit for bit, for every bit generator (tests/sensing), and the generators advance exactly as
``rng.standard_normal(out=...)`` then ``rng.random(out=...)`` would advance them. That lets the rig loop draw env b's
numbers inside its (parallel) per-env body instead of in a Python loop before it.

Drift: the random walk is exact at knots every ``n_knot`` base samples (about 1 s, a multiple of the reading
period; see ``suite.py``) and linearly interpolated between them (the Brownian-bridge mean). The state keeps the
knot values on either side, ``drift_prev`` and ``drift_next``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit
from numba.core import cgutils, types
from numba.core.extending import intrinsic
from numba.np.random.distributions import random_standard_normal
from numba.np.random.generator_core import next_double

# One record per channel (C,): the kernel's parameters of a reading, packed by pack.pack_channel_params
CHANNEL_PARAM_DTYPE = np.dtype(
    [
        ("noise", "f8"),  # [unit] σ of the white noise (before the env's noise scale)
        ("bias", "f8"),  # [unit] constant offset
        ("drift", "f8"),  # [unit] σ of the drift random walk per knot
        ("quantum", "f8"),  # [unit] 0: none
        ("p_drop", "f8"),  # [-] dropout probability per reading
        ("p_hold", "f8"),  # [-] hold (stale reading) probability per reading
        ("p_start", "f8"),  # [-] probability that a burst gap starts at a reading
        ("log_cont", "f8"),  # [-] log(1 − q): per-sample end probability q of a gap
        ("lower", "f8"),  # [unit] clip
        ("upper", "f8"),
        ("hyst", "f8"),  # [unit] backlash band width
        ("delay", "i8"),  # [samples] transport delay
        ("period", "i8"),  # [samples] reading period
        ("knot", "i8"),  # [samples] drift knot spacing (a multiple of the period)
        ("hold_between", "?"),  # a slow channel repeats its last reading between readings (else NaN)
        ("has_noise", "?"),
        ("has_drift", "?"),
        ("has_event", "?"),  # a uniform is drawn per reading (gap start, dropout, hold)
        ("surface", "?"),  # a surface channel (the logger gap applies)
        ("general", "?"),  # needs the whole error model (else the fast path: noise, bias, quantum, clip)
    ],
    align=True,
)
# One record per env and channel (B, C): the channel's state and its cursors into this step's draws
CHANNEL_STATE_DTYPE = np.dtype(
    [
        ("drift_prev", "f8"),  # [unit] drift at the last knot
        ("drift_next", "f8"),  # [unit] and at the next one
        ("offset", "f8"),  # [unit] calibration offset drawn at reset
        ("reg", "f8"),  # [unit] last reported value
        ("gap", "i8"),  # [samples] burst gap remaining
        ("play", "f8"),  # [unit] position of the backlash element
        ("cz", "i8"),  # cursor into this step's normals (advanced)
        ("cu", "i8"),  # cursor into this step's uniforms (advanced)
        ("cz_end", "i8"),  # where the cursors must end (checked after the step)
        ("cu_end", "i8"),
    ],
    align=True,
)
# One record per env (B,): its sample counter, noise scale, logger gap and this step's draw counts
SENSOR_STATE_DTYPE = np.dtype(
    [
        ("k", "i8"),  # base samples since reset at the start of the step
        ("scale", "f8"),  # [-] noise scale (config × the env's factor)
        ("lg_gap", "i8"),  # [samples] logger gap remaining
        ("nz", "i8"),  # normals this step
        ("nu", "i8"),  # uniforms this step
        ("ready", "?"),  # reset at least once
    ],
    align=True,
)
DRAW_NORMAL, DRAW_UNIFORM = 0, 1  # rows of the draws array (B, 2, N)

# columns of the per-env generator pointer table (SensorBank.rng_pointers): the bit generator's state address and
# its next_uint64 / next_uint32 / next_double function pointers
R_STATE, R_NEXT_U64, R_NEXT_U32, R_NEXT_DOUBLE = range(4)
N_RPTR = 4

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


_BITGEN = types.NumPyRandomBitGeneratorType("bit_generator")


@intrinsic
def _bit_generator(typingctx, state, next_u64, next_u32, next_dbl):  # pragma: no cover - compiled
    """numba's bit-generator record (what it unboxes from ``Generator.bit_generator``) from raw addresses."""
    sig = _BITGEN(state, next_u64, next_u32, next_dbl)

    def codegen(context, builder, signature, args):
        st = cgutils.create_struct_proxy(_BITGEN)(context, builder)
        st.state_address = args[0]
        st.state = args[0]
        st.fnptr_next_uint64 = args[1]
        st.fnptr_next_uint32 = args[2]
        st.fnptr_next_double = args[3]
        st.bit_generator = args[0]
        return st._getvalue()

    return sig, codegen


@njit(cache=True)
def draw_env(ptrs, b, sen, draws):
    """Env b's draws of a step from its own generator (pointer row ``ptrs[b]``): ``sen[b].nz`` standard normals into
    ``draws[b, DRAW_NORMAL]``, then ``sen[b].nu`` uniforms on [0, 1) into ``draws[b, DRAW_UNIFORM]`` — NumPy's
    numbers (``rng.standard_normal`` then ``rng.random``), bit for bit."""
    bg = _bit_generator(ptrs[b, R_STATE], ptrs[b, R_NEXT_U64], ptrs[b, R_NEXT_U32], ptrs[b, R_NEXT_DOUBLE])  # type: ignore[call-arg,var-annotated]
    for j in range(sen[b].nz):
        draws[b, DRAW_NORMAL, j] = random_standard_normal(bg)
    for j in range(sen[b].nu):
        draws[b, DRAW_UNIFORM, j] = next_double(bg)


@njit(cache=True)
def draw_all(ptrs, sen, draws):
    """:func:`draw_env` for every env, in env order (generators shared between envs draw in that order)."""
    for b in range(sen.shape[0]):
        draw_env(ptrs, b, sen, draws)


@njit(cache=True, inline="always")
def _channel_draws(p, k0, k1):
    """(normals, uniforms) one channel consumes over base samples (k0, k1]: a noise normal per reading, a drift
    normal per knot, a uniform per reading when it has events."""
    n_read = k1 // p.period - k0 // p.period
    nz = (n_read if p.has_noise else 0) + (k1 // p.knot - k0 // p.knot if p.has_drift else 0)
    return nz, (n_read if p.has_event else 0)


@njit(cache=True)
def count_draws(sen: np.ndarray, n_s: int, chp: np.ndarray, logger: bool) -> None:
    """Numbers of normals ``sen[b].nz`` and uniforms ``sen[b].nu`` env b consumes in the next ``n_s`` samples."""
    for b in range(sen.shape[0]):
        e = sen[b]
        k0 = e.k
        k1 = k0 + n_s
        a = 0
        n_u = n_s if logger else 0
        for c in range(chp.shape[0]):
            dz, du = _channel_draws(chp[c], k0, k1)
            a += dz
            n_u += du
        e.nz = a
        e.nu = n_u


# ------------------------------------------------------------------------------------------------------------
# Sample by sample: one base sample of every channel at a time, so that the rig can act on a reading as soon as
# it is taken (the compiled control loop calls :func:`sense_sample` at each sensor instant). Draws of a step are
# laid out as the module docstring says: the logger-gap uniforms first, then channel by channel; per-channel
# cursors ``cz``/``cu`` of CHANNEL_STATE_DTYPE point into the draws. (Before the rig sensed in the loop, a
# channel-by-channel kernel did the same; the golden env outputs pin that the two agree bit for bit.)
# ------------------------------------------------------------------------------------------------------------


class SensorArrays(NamedTuple):
    """Everything :func:`sense_sample` reads and writes for one control step (arrays of the bank)."""

    chp: np.ndarray  # (C,) CHANNEL_PARAM_DTYPE
    chs: np.ndarray  # (B, C) CHANNEL_STATE_DTYPE (advanced)
    sen: np.ndarray  # (B,) SENSOR_STATE_DTYPE
    draws: np.ndarray  # (B, 2, N) this step's standard normals (row DRAW_NORMAL) and uniforms (DRAW_UNIFORM)
    lmask: np.ndarray  # (B, S) logger gap per sample of this step
    buf: np.ndarray  # (B, C, D) delay lines


class StepDraws(NamedTuple):
    """How one step draws (:meth:`SensorBank.begin`): ``n_s`` samples, the logger-gap model, and whether each env
    draws at the start of its body in the rig loop (``deferred``) or the draws were made before it."""

    ptrs: np.ndarray  # (B, N_RPTR) uint64 generator pointers
    n_s: int  # samples of the step
    lg_p_start: float  # logger-gap start probability per sample
    lg_log_cont: float
    deferred: bool


DrawPlan = StepDraws  # the name before issue 22


@njit(cache=True)
def begin_env(b, plan, sa):
    """Cursors of env ``b``'s channels into its draws of the next ``plan.n_s`` samples (start ``cz``/``cu``, end
    ``cz_end``/``cu_end``) and its logger-gap mask (which consumes its first ``n_s`` uniforms), after its draws."""
    chp, chs, sen, draws, lmask = sa.chp, sa.chs, sa.sen, sa.draws, sa.lmask
    n_s = plan.n_s
    e = sen[b]
    k0 = e.k
    k1 = k0 + n_s
    iz = 0
    iu = 0
    if plan.lg_p_start > 0.0:
        r = e.lg_gap
        for s in range(n_s):
            w = draws[b, DRAW_UNIFORM, s]
            if r > 0:
                lmask[b, s] = True
                r -= 1
            elif w < plan.lg_p_start:
                lmask[b, s] = True
                r = _gap_length(w / plan.lg_p_start, plan.lg_log_cont) - 1
            else:
                lmask[b, s] = False
        e.lg_gap = r
        iu = n_s
    else:
        for s in range(n_s):
            lmask[b, s] = False
    for c in range(chp.shape[0]):
        p, st = chp[c], chs[b, c]
        st.cz = iz
        st.cu = iu
        dz, du = _channel_draws(p, k0, k1)
        iz += dz
        iu += du
        st.cz_end = iz
        st.cu_end = iu


@njit(cache=True)
def begin_step(plan, sa):
    """:func:`begin_env` for every env."""
    for b in range(sa.sen.shape[0]):
        begin_env(b, plan, sa)


@njit(cache=True, inline="always")
def run_plan(plan, b, sa):
    """Env b's draws and cursors of a deferred :class:`StepDraws` (nothing if the draws were made before)."""
    if plan.deferred:
        draw_env(plan.ptrs, b, sa.sen, sa.draws)
        begin_env(b, plan, sa)


@njit(cache=True)
def cursors_at_end(chs):
    """True when every channel consumed exactly its counted draws (the check after a step)."""
    for b in range(chs.shape[0]):
        for c in range(chs.shape[1]):
            st = chs[b, c]
            if st.cz != st.cz_end or st.cu != st.cu_end:
                return False
    return True


@njit(cache=True, inline="always")
def _quantised(p, x):
    """``x`` rounded to the channel's quantum (when it has one) and clipped to its range."""
    q = p.quantum
    if q > 0.0:
        x = math.floor(x * (1.0 / q) + 0.5) * q
    if x < p.lower:
        x = p.lower
    elif x > p.upper:
        x = p.upper
    return x


def _make_sense_sample(general: bool):
    """:func:`sense_sample` (``general``: channels that need the whole error model go through
    :func:`_sense_channel`) or its fast twin (every channel on the fast path). The fast path is written once, here;
    the twin exists because the mere presence of the out-of-line branch slows the loop about threefold."""

    @njit(cache=True, inline="always")
    def sense_sample(chp, chs, sen, draws, lmask, buf, b, s, true, out):
        """Sense base sample ``s`` of this step of env ``b``: ``true[b, s, :C]`` → ``out[b, s, :C]``, NaN if missing.

        Channels read every sample with white noise, bias, quantisation and clip only (the paper's preset) take the
        inlined fast path; the others (``chp[c].general``) go through :func:`_sense_channel` (kept out of line:
        inlining it slows the fast path about tenfold). The arrays are the fields of :class:`SensorArrays`.
        """
        sc = sen[b].scale
        for c in range(chp.shape[0]):
            p, st = chp[c], chs[b, c]
            if general:  # a closure constant: the fast twin compiles without this branch
                if p.general:
                    g = sen[b].k + 1 + s
                    out[b, s, c] = _sense_channel(p, st, draws, buf, b, c, g, lmask[b, s], sc, true[b, s, c])
                    continue
            x = true[b, s, c] + (p.bias + st.offset)
            if p.has_noise:
                x += (p.noise * sc) * draws[b, DRAW_NORMAL, st.cz]
                st.cz += 1
            x = _quantised(p, x)
            out[b, s, c] = x
            st.reg = x

    return sense_sample


sense_sample = _make_sense_sample(True)
sense_sample_fast = _make_sense_sample(False)


@njit(cache=True, inline="always")
def _delayed_and_played(p, st, buf, b, c, g, true_value):
    """The true value after the transport delay (the delay line ``buf[b, c]``) and the backlash element."""
    dly = p.delay
    if dly > 0:
        slot = g % dly
        tv = buf[b, c, slot]
        buf[b, c, slot] = true_value
    else:
        tv = true_value
    if p.hyst > 0.0:  # backlash: the element moves only when the value leaves the band around it
        st.play = min(max(st.play, tv - 0.5 * p.hyst), tv + 0.5 * p.hyst)
        tv = st.play
    return tv


@njit(cache=True, inline="always")
def _reading_event(p, st, draws, b, missing):
    """A reading's event from one uniform (when the channel has events): (missing, stale); may start a gap."""
    stale = False
    if p.has_event:
        w = draws[b, DRAW_UNIFORM, st.cu]
        st.cu += 1
        if not missing:
            p_start = p.p_start
            if w < p_start:
                missing = True
                st.gap = _gap_length(w / p_start, p.log_cont) - 1
            else:
                v = (w - p_start) * (1.0 / (1.0 - p_start) if p_start < 1.0 else 0.0)
                if v < p.p_drop:
                    missing = True
                elif v < p.p_drop + p.p_hold:
                    stale = True
    return missing, stale


@njit(cache=True, error_model="numpy")
def _sense_channel(p, st, draws, buf, b, c, g, logger_gap, sc, true_value):
    """One sample of one channel with the whole error model (delay, hysteresis, slow reading period, drift, gaps,
    dropouts, hold): its parameters ``p`` (CHANNEL_PARAM_DTYPE) and state ``st`` (CHANNEL_STATE_DTYPE, advanced);
    returns the reading, NaN if missing. Kept out of line (inlined, it slows the fast path of :func:`sense_sample`
    several times); array rows are indexed here, not passed as views (a view per call costs as much again)."""
    tv = _delayed_and_played(p, st, buf, b, c, g, true_value)
    knot_phase = g % p.knot
    missing = False
    if st.gap > 0:
        missing = True
        st.gap -= 1
    if p.surface and logger_gap:
        missing = True
    if g % p.period != 0:  # between readings of a slow channel
        return np.nan if (missing or not p.hold_between) else st.reg
    x = tv + (p.bias + st.offset)
    if p.has_noise:
        x += (p.noise * sc) * draws[b, DRAW_NORMAL, st.cz]
        st.cz += 1
    if p.has_drift:
        if knot_phase == 0:  # a knot (always a reading: n_knot is a multiple of per)
            st.drift_prev = st.drift_next
            st.drift_next = st.drift_next + p.drift * sc * draws[b, DRAW_NORMAL, st.cz]
            st.cz += 1
            x += st.drift_prev
        else:
            d0 = st.drift_prev
            x += d0 + (st.drift_next - d0) * (knot_phase * (1.0 / p.knot))
    x = _quantised(p, x)
    missing, stale = _reading_event(p, st, draws, b, missing)
    if missing:
        return np.nan
    if stale:
        return st.reg
    st.reg = x
    return x


def _make_sense_samples(general: bool):
    """:func:`sense_samples` over :func:`sense_sample` (``general``) or its fast twin."""

    @njit(cache=True)
    def sense_samples(sa, true, out):
        """All samples of all envs of one step, sample by sample."""
        chp, chs, sen, draws, lmask, buf = sa
        for b in range(true.shape[0]):
            for s in range(true.shape[1]):
                if general:
                    sense_sample(chp, chs, sen, draws, lmask, buf, b, s, true, out)
                else:
                    sense_sample_fast(chp, chs, sen, draws, lmask, buf, b, s, true, out)

    return sense_samples


SENSE_SAMPLES = {general: _make_sense_samples(general) for general in (False, True)}
