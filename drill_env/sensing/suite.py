"""A bank of rig sensor suites over B environments: :class:`SensorBank`.

Each control step the physics gives the true value of every channel at each base sensor sample, ``true`` of
shape (B, S, C); :meth:`SensorBank.sense` returns what the rig reports, ``measured`` of the same shape with NaN
where a sample is missing. The error model is that of :mod:`drill_env.sensing.channels`.

Randomness: env b draws only from its own ``numpy.random.Generator`` (given at :meth:`SensorBank.reset`), per
call first all its standard normals, then all its uniforms, in a fixed order that depends on the configuration,
on S and on env b's own sample counter, never on B or on the other envs. So a bank of B envs equals B banks of
one env with the same generators, bit for bit. The draw layout is per call: sensing 2·S samples at once and S
samples twice give different (equally distributed) noise.

State (sample counter, drift, calibration offsets, last reported values, gap counters, delay buffers) lives in
plain NumPy arrays; the bank pickles and deep-copies and the copy continues identically (generators included).
:meth:`SensorBank.state_dict` / :meth:`SensorBank.load_state_dict` expose it as a dict of arrays.
"""

from __future__ import annotations

import ctypes
from collections.abc import Sequence
from typing import Any

import numpy as np

from drill_env.sensing._kernel import (
    CHANNEL_STATE_DTYPE,
    N_RPTR,
    R_NEXT_DOUBLE,
    R_NEXT_U32,
    R_NEXT_U64,
    R_STATE,
    SENSE_SAMPLES,
    SENSOR_STATE_DTYPE,
    SensorArrays,
    StepDraws,
    begin_step,
    count_draws,
    cursors_at_end,
    draw_all,
    sense_sample,
    sense_sample_fast,
)
from drill_env.sensing.config import SensorConfig
from drill_env.sensing.pack import log_continue, pack_channel_params, start_prob

# state_dict keys and where each lives: (record array, field) or a plain array attribute
_STATE_KEYS = (
    "k",
    "scale",
    "drift_prev",
    "drift_next",
    "offset",
    "register",
    "gap_remaining",
    "logger_gap_remaining",
    "delay_buffer",
    "ready",
    "hysteresis_play",
)
_STATE_FIELDS = {
    "k": ("_sen", "k"),
    "scale": ("_sen", "scale"),
    "drift_prev": ("_chs", "drift_prev"),
    "drift_next": ("_chs", "drift_next"),
    "offset": ("_chs", "offset"),
    "register": ("_chs", "reg"),
    "gap_remaining": ("_chs", "gap"),
    "logger_gap_remaining": ("_sen", "lg_gap"),
    "delay_buffer": ("_buf", None),
    "ready": ("_sen", "ready"),
    "hysteresis_play": ("_chs", "play"),
}


class SensorBank:
    """Sensor suites of B environments with explicit state; see the module docstring.

    Args:
        config: the sensor configuration (shared by all envs).
        n_envs: B ≥ 1.
    """

    def __init__(self, config: SensorConfig, n_envs: int) -> None:
        if not isinstance(config, SensorConfig):
            raise ValueError(f"SensorBank.config must be a SensorConfig, got {type(config).__name__}")
        if isinstance(n_envs, bool) or not isinstance(n_envs, (int, np.integer)) or n_envs < 1:
            raise ValueError(f"SensorBank.n_envs must be an integer in [1, inf), got {n_envs!r}")
        self.config = config
        self.n_envs = int(n_envs)
        self._chp = pack_channel_params(config)
        n_c = config.n_channels
        dt = config.sample_period_s
        self._lg_p = start_prob(config.logger_gap_prob_per_s, dt)
        self._lg_log_cont = log_continue(config.logger_gap_mean_s, dt)
        self._has_logger = self._lg_p > 0.0
        self._bias_std = np.array([c.bias_std for c in config.channels])
        self._bias_idx = np.flatnonzero(self._bias_std > 0.0)
        self._drift_idx = np.flatnonzero(self._chp["has_drift"])
        d_max = int(self._chp["delay"].max(initial=0))
        b = self.n_envs
        self._sen = np.zeros(b, SENSOR_STATE_DTYPE)  # per env: sample counter, noise scale, logger gap, draws
        self._sen["scale"] = float(config.noise_scale)
        # per env and channel: drift, offset, last value, gap, backlash, draw cursors
        self._chs = np.zeros((b, n_c), CHANNEL_STATE_DTYPE)
        self._buf = np.zeros((b, n_c, d_max))
        self._pending = 0  # samples of an open begin()
        self._all_ready = False  # every env reset once (then always: reset keeps them ready)
        self._lmask: np.ndarray | None = None
        self._all_fast = not bool(np.any(self._chp["general"]))
        self._rngs: list[np.random.Generator | None] = [None] * b
        # the generators' pointers (rng_pointers), rebuilt when generators change; the draw buffer, reused
        self._ptrs: np.ndarray | None = None
        self._ptrs_unique = False
        self._draws: np.ndarray | None = None

    @property
    def _drift_prev(self) -> np.ndarray:
        """Drift at the last knot per env and channel (B, C), a view."""
        return self._chs["drift_prev"]

    # ---------------------------------------------------------------- info

    @property
    def all_fast(self) -> bool:
        """Every channel is read each sample with white noise, bias, quantisation and clip only (no delay, drift,
        events, hysteresis or logger gaps): the kernel's fast path serves them all."""
        return self._all_fast

    @property
    def sense_fn(self) -> Any:
        """The compiled per-sample sensing function for this suite (:func:`~drill_env.sensing._kernel.sense_sample`
        or its fast-path twin)."""
        return sense_sample_fast if self._all_fast else sense_sample

    @property
    def channel_names(self) -> tuple[str, ...]:
        """Names along the channel axis C."""
        return self.config.channel_names

    @property
    def n_channels(self) -> int:
        """C."""
        return self.config.n_channels

    @property
    def sample_period_s(self) -> float:
        """Base sample period. # [s]"""
        return self.config.sample_period_s

    @property
    def rngs(self) -> tuple[np.random.Generator | None, ...]:
        """The per-env generators (None for an env never reset)."""
        return tuple(self._rngs)

    # ---------------------------------------------------------------- reset

    def reset(
        self,
        rngs: Sequence[np.random.Generator],
        initial_true: np.ndarray,
        *,
        env_ids: Sequence[int] | np.ndarray | None = None,
        noise_scale: float | Sequence[float] | np.ndarray | None = None,
        extra_offset: np.ndarray | None = None,
    ) -> None:
        """Start new episodes.

        Args:
            rngs: one generator per reset env (its own child generator, so its noise depends on nothing else).
                The bank keeps and advances them.
            initial_true: (n, C) or (C,) true values at the reset instant: the pre-history of the delay buffers
                and the first "last reported value".
            env_ids: the envs to reset (default: all, in order); the others are untouched.
            noise_scale: per-env factor (scalar or (n,)) on top of ``config.noise_scale``, for domain randomisation.
            extra_offset: (n, C) calibration offsets added to the drawn ones (domain randomisation; None: none).

        Draws, per env: one standard normal per channel with ``bias_std > 0`` (calibration offset), then one per
        channel with drift (its first knot value), each in channel order.
        """
        ids = self._reset_ids(env_ids)
        n = ids.size
        rngs = list(rngs)
        if len(rngs) != n or not all(isinstance(r, np.random.Generator) for r in rngs):
            raise ValueError(
                f"SensorBank.reset: rngs must be {n} numpy.random.Generator objects, got {len(rngs)}"
            )
        init, factor = self._reset_inputs(initial_true, noise_scale, n)
        if extra_offset is not None:
            extra_offset = np.asarray(extra_offset, dtype=np.float64)
            if extra_offset.shape != (n, self.n_channels) or not np.all(np.isfinite(extra_offset)):
                raise ValueError(
                    f"SensorBank.reset: extra_offset must be finite with shape ({n}, {self.n_channels}), "
                    f"got {extra_offset.shape}"
                )
        self._ptrs = None
        for j, b in enumerate(ids):
            self._rngs[b] = rngs[j]
            extra = None if extra_offset is None else extra_offset[j]
            self._reset_env(int(b), rngs[j], init[j], self.config.noise_scale * float(factor[j]), extra)

    def _reset_ids(self, env_ids: Sequence[int] | np.ndarray | None) -> np.ndarray:
        if env_ids is None:
            return np.arange(self.n_envs)
        raw = np.asarray(env_ids)
        if raw.size and raw.dtype.kind not in "iu":  # a boolean mask or floats would be silently cast
            raise ValueError(
                f"SensorBank.reset: env_ids must be distinct integers in [0, {self.n_envs}), got dtype {raw.dtype}"
            )
        ids = raw.astype(np.int64).reshape(-1)
        if ids.size == 0 or np.any(ids < 0) or np.any(ids >= self.n_envs) or np.unique(ids).size != ids.size:
            raise ValueError(
                f"SensorBank.reset: env_ids must be distinct integers in [0, {self.n_envs}), got {ids}"
            )
        return ids

    def _reset_inputs(
        self, initial_true: np.ndarray, noise_scale: float | Sequence[float] | np.ndarray | None, n: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """(initial true values (n, C), noise factors (n,)), checked."""
        c = self.n_channels
        init = np.asarray(initial_true, dtype=np.float64)
        if init.shape == (c,):
            init = np.broadcast_to(init, (n, c))
        if init.shape != (n, c) or not np.all(np.isfinite(init)):
            raise ValueError(
                f"SensorBank.reset: initial_true must be finite with shape ({n}, {c}) or ({c},), got {init.shape}"
            )
        if noise_scale is None:
            return init, np.ones(n)
        factor = np.asarray(noise_scale, dtype=np.float64)
        if factor.shape not in ((), (n,)):
            raise ValueError(
                f"SensorBank.reset: noise_scale must be a scalar or have shape ({n},), got {factor.shape}"
            )
        factor = np.broadcast_to(factor, (n,))
        if not np.all(np.isfinite(factor)) or np.any(factor < 0.0):
            raise ValueError(f"SensorBank.reset: noise_scale must be in [0, inf), got {noise_scale!r}")
        return init, factor

    def _reset_env(
        self,
        b: int,
        rng: np.random.Generator,
        init: np.ndarray,
        scale: float,
        extra: np.ndarray | None = None,
    ) -> None:
        """Env ``b``'s state at reset: calibration offsets and first drift knots drawn from ``rng``, delay lines
        and backlash at the true values ``init`` (C,), the first "last reported value" through quantum and clip."""
        chp = self._chp
        sen, chs = self._sen[b], self._chs[b]
        sen["scale"] = scale
        chs["offset"] = 0.0
        if self._bias_idx.size:
            zb = rng.standard_normal(self._bias_idx.size)
            chs["offset"][self._bias_idx] = self._bias_std[self._bias_idx] * scale * zb
        if extra is not None:
            chs["offset"] += extra
        sen["k"] = 0
        chs["drift_prev"] = 0.0
        chs["drift_next"] = 0.0
        if self._drift_idx.size:
            zd = rng.standard_normal(self._drift_idx.size)
            chs["drift_next"][self._drift_idx] = chp["drift"][self._drift_idx] * scale * zd
        chs["gap"] = 0
        sen["lg_gap"] = 0
        self._buf[b] = init[:, None]
        chs["play"] = init
        x = init + chp["bias"] + chs["offset"]
        q = chp["quantum"]
        inv_q = np.divide(1.0, q, out=np.zeros_like(q), where=q > 0.0)
        x = np.where(q > 0.0, np.floor(x * inv_q + 0.5) * q, x)  # as in the kernel
        chs["reg"] = np.clip(x, chp["lower"], chp["upper"])
        sen["ready"] = True

    # ---------------------------------------------------------------- sense

    def sense(self, true: np.ndarray) -> np.ndarray:
        """Measured values (B, S, C), NaN where missing, from the true values (B, S, C) at the next S samples.

        Raises:
            RuntimeError: an env was never reset.
            ValueError: ``true`` has the wrong shape or holds NaN/inf (a true value is never missing).
        """
        self._check_ready()
        t = np.ascontiguousarray(true, dtype=np.float64)
        b, c = self.n_envs, self.n_channels
        if t.ndim != 3 or t.shape[0] != b or t.shape[2] != c or t.shape[1] < 1:
            raise ValueError(
                f"SensorBank.sense: true must have shape ({b}, S ≥ 1, {c}), got {np.shape(true)}"
            )
        if not np.isfinite(t).all():
            bad = np.argwhere(~np.isfinite(t))[0]
            raise ValueError(
                f"SensorBank.sense: true must be finite, got {t[tuple(bad)]} at env {bad[0]}, sample {bad[1]}, "
                f"channel {self.channel_names[bad[2]]}"
            )
        sa, counts = self.begin(t.shape[1])
        out = np.empty_like(t)
        SENSE_SAMPLES[not self._all_fast](sa, t, out)
        self.end(sa, counts)
        return out

    def begin(self, n_samples: int) -> tuple[SensorArrays, StepDraws]:
        """Draw the random numbers of the next ``n_samples`` samples of every env and return the arrays the
        compiled :func:`~drill_env.sensing._kernel.sense_sample` works on (and the step's draw plan for :meth:`end`).

        For a loop that senses sample by sample (the rig acting on its readings inside the compiled control
        step); :meth:`sense` is ``begin`` + every sample + ``end``.
        """
        return self._begin(n_samples, defer=False)

    def begin_deferred(self, n_samples: int) -> tuple[SensorArrays, StepDraws]:
        """:meth:`begin` leaving the draws to the compiled loop: the loop runs
        :func:`~drill_env.sensing._kernel.run_plan` for env b before sensing env b (so the draws run inside a
        parallel per-env section). Same numbers as :meth:`begin`. When envs share a generator the draws are made
        here in env order instead (``plan.deferred`` False) and ``run_plan`` does nothing."""
        return self._begin(n_samples, defer=True)

    def rng_pointers(self) -> np.ndarray:
        """(B, 4) uint64: per env, its bit generator's state address and ``next_uint64`` / ``next_uint32`` /
        ``next_double`` function pointers (``bit_generator.ctypes``), for :func:`~drill_env.sensing._kernel.draw_env`.
        Rebuilt after a reset, a :meth:`load_state_dict`, a copy or an unpickling (addresses are per process)."""
        if self._ptrs is None:
            ptrs = np.zeros((self.n_envs, N_RPTR), dtype=np.uint64)
            for i, rng in enumerate(self._rngs):
                if rng is None:
                    continue
                ct = rng.bit_generator.ctypes
                ptrs[i, R_STATE] = ct.state_address
                ptrs[i, R_NEXT_U64] = ctypes.cast(ct.next_uint64, ctypes.c_void_p).value or 0
                ptrs[i, R_NEXT_U32] = ctypes.cast(ct.next_uint32, ctypes.c_void_p).value or 0
                ptrs[i, R_NEXT_DOUBLE] = ctypes.cast(ct.next_double, ctypes.c_void_p).value or 0
            self._ptrs_unique = bool(np.unique(ptrs[:, R_STATE]).size == self.n_envs)
            self._ptrs = ptrs
        return self._ptrs

    def _check_ready(self) -> None:
        if not self._all_ready:
            ready = self._sen["ready"]
            if not ready.all():
                raise RuntimeError(
                    f"SensorBank.sense: reset the envs first (not reset: {np.flatnonzero(~ready).tolist()})"
                )
            self._all_ready = True

    def _begin(self, n_samples: int, defer: bool) -> tuple[SensorArrays, StepDraws]:
        self._check_ready()
        b, s = self.n_envs, int(n_samples)
        ptrs = self.rng_pointers()
        count_draws(self._sen, s, self._chp, self._has_logger)
        m = max(int(self._sen["nz"].max()), int(self._sen["nu"].max()), 1)
        # the draw buffer is grown once (the counts vary by one sample at most)
        if self._draws is None or self._draws.shape[2] < m:
            self._draws = np.empty((b, 2, max(m, 0 if self._draws is None else self._draws.shape[2])))
        if self._lmask is None or self._lmask.shape[1] != s:  # reused step after step (all overwritten)
            self._lmask = np.empty((b, s), dtype=np.bool_)
        deferred = defer and self._ptrs_unique
        plan = StepDraws(ptrs, s, self._lg_p, self._lg_log_cont, deferred)
        sa = SensorArrays(self._chp, self._chs, self._sen, self._draws, self._lmask, self._buf)
        if not deferred:
            draw_all(ptrs, self._sen, self._draws)
            begin_step(plan, sa)
        self._pending = s
        return sa, plan

    def __getstate__(self) -> dict[str, Any]:
        d = self.__dict__.copy()
        d["_ptrs"] = None  # addresses of this process's generators: a copy rebuilds them for its own
        d["_draws"] = None
        return d

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)

    def last_reported(self, env_ids: np.ndarray) -> np.ndarray:
        """The last value each channel reported (the reset value before any sample), (n, C)."""
        return self._chs["reg"][np.asarray(env_ids)].copy()

    def calibration_error(self, env_ids: np.ndarray) -> np.ndarray:
        """Constant error of each channel: configured bias plus the calibration offset drawn at reset, (n, C)."""
        return self._chp["bias"][None, :] + self._chs["offset"][np.asarray(env_ids)]

    def end(self, sa: SensorArrays, plan: StepDraws) -> None:
        """Close a :meth:`begin`: check every draw was consumed and advance the sample counters."""
        if not cursors_at_end(sa.chs):  # pragma: no cover
            raise RuntimeError("SensorBank: random draws consumed differ from those counted (bug)")
        self._sen["k"] += self._pending
        self._pending = 0

    def sense_one(self, true_sc: np.ndarray) -> np.ndarray:
        """:meth:`sense` for a bank of one env: (S, C) → (S, C)."""
        if self.n_envs != 1:
            raise ValueError(f"SensorBank.sense_one needs n_envs == 1, got {self.n_envs}")
        return self.sense(np.asarray(true_sc, dtype=np.float64)[None])[0]

    # ---------------------------------------------------------------- state

    def _state_array(self, key: str) -> np.ndarray:
        where, name = _STATE_FIELDS[key]
        arr = getattr(self, where)
        return arr if name is None else arr[name]

    def state_dict(self, include_rng: bool = True) -> dict[str, Any]:
        """Copy of the state as a dict of arrays (and the generators' states when ``include_rng``)."""
        d: dict[str, Any] = {key: self._state_array(key).copy() for key in _STATE_KEYS}
        if include_rng:
            d["rng_states"] = [None if r is None else r.bit_generator.state for r in self._rngs]
        return d

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore a :meth:`state_dict` (of a bank with the same configuration and B).

        Generator states, if present, are written into the bank's generators (new ones are made where the bank
        has none), so generators shared with the caller are rewound too.
        """
        mine = self.state_dict(include_rng=False)
        for key in _STATE_KEYS:
            if key not in state:
                raise ValueError(f"SensorBank.load_state_dict: state lacks {key!r}")
            a = np.asarray(state[key])
            if a.shape != mine[key].shape:
                raise ValueError(
                    f"SensorBank.load_state_dict: {key} must have shape {mine[key].shape}, got {a.shape}"
                )
        rs = state.get("rng_states")
        if rs is not None:
            if len(rs) != self.n_envs:
                raise ValueError(f"SensorBank.load_state_dict: rng_states must have {self.n_envs} entries")
            for i, st in enumerate(rs):
                if st is not None and not (
                    isinstance(st, dict)
                    and isinstance(getattr(np.random, str(st.get("bit_generator")), None), type)
                ):
                    raise ValueError(
                        f"SensorBank.load_state_dict: rng_states[{i}] must be None or a numpy bit-generator state"
                    )
        ready = np.asarray(state["ready"], dtype=bool)
        sources = self._rngs if rs is None else rs
        orphans = [i for i in range(self.n_envs) if ready[i] and sources[i] is None]
        if orphans:  # sense() would have no generator to draw from
            raise ValueError(
                f"SensorBank.load_state_dict: envs {orphans} are ready but have no generator state"
            )
        # all checked: now write (so a rejected state leaves the bank as it was)
        for key in _STATE_KEYS:
            self._state_array(key)[...] = np.asarray(state[key])
        self._all_ready = False
        self._ptrs = None
        if rs is not None:
            for i, st in enumerate(rs):
                if st is None:
                    self._rngs[i] = None
                    continue
                rng = self._rngs[i]
                if rng is None or type(rng.bit_generator).__name__ != st["bit_generator"]:
                    rng = np.random.Generator(getattr(np.random, st["bit_generator"])())
                    self._rngs[i] = rng
                rng.bit_generator.state = st


def sense_record(config: SensorConfig, true: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """What the sensor suite reports over a whole record of one env: measured (T, C) from true (T, C).

    A :class:`SensorBank` of one env, reset on the first true sample (the delay lines' pre-history and the first
    "last reported value") with ``rng``, then sensed in one call of T samples (the draw layout of
    :meth:`SensorBank.sense` with S = T). NaN where a sample is missing. For records sensed offline (the
    observer benchmark); the env senses step by step with its own bank.

    Raises:
        ValueError: ``true`` is not (T ≥ 1, C) with C the configuration's channels, or is not finite.
    """
    t = np.asarray(true, dtype=np.float64)
    if t.ndim != 2 or t.shape[0] < 1 or t.shape[1] != config.n_channels:
        raise ValueError(
            f"sense_record: true must have shape (T >= 1, {config.n_channels}) for channels "
            f"{config.channel_names}, got {t.shape}"
        )
    bank = SensorBank(config, 1)
    bank.reset([rng], t[0])
    return bank.sense(t[None])[0]
