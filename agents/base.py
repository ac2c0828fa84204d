"""Common machinery of the baseline controllers: SB3's ``predict`` signature over per-env state arrays.

A controller sees only the 12 observation channels (``drill_env.envs.OBS_FIELDS``), never ``info``. It keeps its
internal state (its own setpoints, timers, filters) in arrays of length N, one row per env of the batch it is
called with, and re-initialises the rows where ``episode_start`` is True. ``predict`` accepts a single observation
(12,) or a batch (N, 12) and returns actions (2,) or (N, 2) in the env's [-1, 1] action box, mapped from WOB [N]
and RPM [rpm] setpoints with :func:`drill_env.envs.spaces.setpoints_to_action`.

If the batch size changes between calls the state is re-allocated and every row starts a new episode.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any, ClassVar

import numpy as np

from drill_env.envs.config import DrillingEnvConfig
from drill_env.envs.observation import OBS_FIELDS, obs_fields
from drill_env.envs.spaces import setpoints_to_action

OBS_INDEX: dict[str, int] = {f[0]: i for i, f in enumerate(OBS_FIELDS)}
I_ROP = OBS_INDEX["rop_m_per_h"]
I_WOB = OBS_INDEX["wob_surface_kn"]
I_TQ = OBS_INDEX["surface_torque_knm"]
I_TQ_STD = OBS_INDEX["surface_torque_std_knm"]
I_RPM = OBS_INDEX["topdrive_rpm"]
I_WOB_SET = OBS_INDEX["wob_setpoint_kn"]
I_RPM_SET = OBS_INDEX["rpm_setpoint"]
N_OBS = len(OBS_FIELDS)  # rows the controllers read (a downhole sub appends more, which they ignore)

BIT_RADIUS_M = 0.108  # [m] 8.5" bit of the paper's Table 2 (the default of mse_from_obs only)


def mse_from_obs(
    obs: np.ndarray, bit_radius_m: float = BIT_RADIUS_M, rop_floor_m_per_h: float = 1.0
) -> np.ndarray:
    """Teale (1965) mechanical specific energy from surface observations [MPa].

    MSE = WOB/A + 2π N T / (A · ROP) with A = π a² the bit area, WOB the surface WOB [N], T the surface torque
    [N·m], N the top-drive speed [rev/s] and ROP the (estimated) rate of penetration [m/s], floored at
    ``rop_floor_m_per_h`` so a stalled bit gives a large finite number. Surface values stand in for the downhole
    ones, as in Dupriest & Koederitz (2005).

    Args:
        obs: observations (..., 12).
        bit_radius_m: a. # [m]
        rop_floor_m_per_h: ROP floor. # [m/h]
    """
    o = np.asarray(obs, dtype=np.float64)
    area = math.pi * bit_radius_m**2
    wob = o[..., I_WOB] * 1e3
    tq = o[..., I_TQ] * 1e3
    n_rev_s = o[..., I_RPM] / 60.0
    rop = np.maximum(o[..., I_ROP], rop_floor_m_per_h) / 3600.0
    return (np.maximum(wob, 0.0) / area + 2.0 * math.pi * n_rev_s * np.abs(tq) / (area * rop)) / 1e6


@dataclass(frozen=True)
class DrillerGuards:
    """The driller's reflexes shared by the seeking controllers (all thresholds from surface data only).

    The rig-dependent thresholds default to None and are read from the config by :func:`guards_for` (the seekers
    call it): on the lumped string (the paper's vertical, wall-free hole) they are exactly the former constants
    (1.0 kN·m, 15 kN·m on the 18 kN·m rig, 12 kN), so the seekers there act as before, bit for bit.

    * stick-slip: when the within-step surface-torque standard deviation exceeds ``stick_slip_std_knm`` (the noise
      floor is ≈ 0.05 kN·m; torsional oscillations give 0.4–3 kN·m) back WOB off by ``backoff_wob_kn`` and raise
      RPM by ``backoff_rpm`` (the standard stick-slip mitigation), at most once per ``cooldown_steps``. None: read
      from the config, :data:`STICK_SLIP_STD_KNM` plus :data:`WALL_TORQUE_SHARE` of the string's rotating wall-
      friction torque (:func:`wall_friction`): the sections of a long string in wall contact stick and slip and
      their friction torque with them, so its surface torque fluctuates by a share of that torque however the
      bit cuts — 1.0 kN·m on the lumped string, 5.5 kN·m in the deviated well (17.9 kN·m of friction torque, where
      the surface torque std is 1.3 kN·m at 80 kN, 2.9–3.4 kN·m at 100–150 kN whatever the RPM, and backing WOB
      off to 60 kN, where it is 0.5 kN·m, costs 60 % of the footage);
    * torque: above ``torque_guard_knm`` WOB is backed off the same way. None: read from the config,
      :data:`TORQUE_GUARD_FRACTION` of the lower of the driller's torque limit (``RigParams.torque_limit_nm``) and
      the top drive's rating (``TopDriveParams.max_torque_nm``) — 15 kN·m on the default rig (18 kN·m limit),
      25 kN·m on the deviated well's (30 kN·m; wellbore friction alone takes 18–20 kN·m there);
    * autodriller tracking: when surface WOB lags the WOB setpoint by more than ``tracking_margin_kn`` the
      autodriller is at its feed-rate limit, so the WOB setpoint is not raised further (and is pulled down to
      surface WOB + margin) — extra setpoint would only be released at once into the next hard layer. None: read
      from the config, :data:`TRACKING_MARGIN_KN` plus :data:`WALL_DRAG_SHARE` of the string's sliding wall drag
      (:func:`wall_friction`; weight hangs on the wall and is released as sections stick and slip, so the surface
      WOB of a string in wall contact lags by a share of it without the autodriller being at its limit) — 12 kN on
      the lumped string, 39 kN in the deviated well (217 kN of drag);
    * stability envelope: RPM ≥ ``envelope_rpm0`` + ``envelope_slope_rpm_per_kn`` · WOB — the driller's
      stick-slip line on a WOB–RPM vibration map (``drill-env map`` shows torsional instability at high WOB and
      low RPM; a stall entering a hard layer trips the top drive within seconds, faster than any feedback). RPM
      is raised to the line (up to the controller's maximum RPM), then WOB is lowered if still above it.
      ``envelope_slope_rpm_per_kn = 0`` switches it off;
    * WOB floor: never below ``min_wob_kn`` — below the wear-flat threshold W_f the bit does not cut, ROP and its
      gradients are zero and a seeking controller would be stuck there.
    """

    stick_slip_std_knm: float | None = None  # [kN·m] None: from the config's string and wellbore
    torque_guard_knm: float | None = None  # [kN·m] None: TORQUE_GUARD_FRACTION of the config's torque limit
    backoff_wob_kn: float = 10.0  # [kN]
    backoff_rpm: float = 20.0  # [rpm]
    cooldown_steps: int = 8
    tracking_margin_kn: float | None = None  # [kN] None: from the config's string and wellbore
    envelope_rpm0: float = 100.0  # [rpm]
    envelope_slope_rpm_per_kn: float = 0.5  # [rpm/kN]
    min_wob_kn: float = 30.0  # [kN]


#: the torque guard as a fraction of the config's torque limit (15 kN·m of the default rig's 18 kN·m)
TORQUE_GUARD_FRACTION = 5.0 / 6.0
#: the stick-slip threshold of a string out of wall contact (the lumped string) [kN·m]
STICK_SLIP_STD_KNM = 1.0
#: the autodriller tracking margin of a string out of wall contact (the lumped string) [kN]
TRACKING_MARGIN_KN = 12.0
#: share of the rotating wall-friction torque added to the stick-slip threshold [-]
WALL_TORQUE_SHARE = 0.25
#: share of the sliding wall drag added to the tracking margin [-]
WALL_DRAG_SHARE = 0.125
#: a step-test seeker's default WOB step as a share of the tracking margin (what the tracking cap lets through)
WOB_STEP_OF_MARGIN = 2.0 / 3.0


def torque_limit_knm(config: DrillingEnvConfig) -> float:
    """The lower of the driller's surface torque limit and the top drive's motor rating of ``config``. # [kN·m]"""
    rig = config.rig
    return min(float(rig.torque_limit_nm), float(rig.top_drive.max_torque_nm)) / 1e3


def wall_friction(config: DrillingEnvConfig) -> tuple[float, float]:
    """(rotating wall-friction torque [kN·m], sliding wall drag [kN]) of ``config``'s string in its well.

    Soft-string torque and drag (:func:`drill_env.physics.torque_drag.torque_drag`, Johancsik et al. 1984) of
    ``config.well_string`` off bottom at the open hole's friction factor (``Wellbore.friction_open``, the higher
    one; the model takes one factor for the whole hole): the surface torque rotating, and the hook-load drop
    from rotating to sliding in (``trip_in``). (0, 0) for the lumped string: its hole is vertical, without wall
    contact (and so is a distributed string in a vertical hole, up to rounding).
    """
    if config.string_model == "lumped":
        return 0.0, 0.0
    from drill_env.physics.torque_drag import torque_drag

    ws = config.well_string
    if ws.trajectory is None:
        return 0.0, 0.0
    mu, rho = float(config.wellbore.friction_open), config.mud_density_kg_per_m3
    rot = torque_drag(ws.trajectory, ws, operation="rotating_off_bottom", friction_factor=mu,
                      mud_density_kg_per_m3=rho)  # fmt: skip
    slide = torque_drag(ws.trajectory, ws, operation="trip_in", friction_factor=mu, mud_density_kg_per_m3=rho)
    return rot.surface_torque_nm / 1e3, max(rot.hookload_n - slide.hookload_n, 0.0) / 1e3


def guards_for(guards: DrillerGuards | None, config: DrillingEnvConfig) -> DrillerGuards:
    """``guards`` (default :class:`DrillerGuards`) with the thresholds left None read from ``config``: the torque
    guard from its torque limits, the stick-slip threshold and the tracking margin from its string's wall friction
    (:func:`wall_friction`; exactly the former 1.0 kN·m and 12 kN on the lumped string)."""
    g = guards if guards is not None else DrillerGuards()
    if g.torque_guard_knm is None:
        # limit * 5 / 6 rather than limit * TORQUE_GUARD_FRACTION: 18 * 5 / 6 is exactly 15.0 (the former default)
        g = replace(g, torque_guard_knm=torque_limit_knm(config) * 5.0 / 6.0)
    if g.stick_slip_std_knm is None or g.tracking_margin_kn is None:
        torque_knm, drag_kn = wall_friction(config)
        ss, margin = STICK_SLIP_STD_KNM, TRACKING_MARGIN_KN
        if torque_knm > 0.0:  # (the lumped string keeps the constants themselves)
            ss = STICK_SLIP_STD_KNM + WALL_TORQUE_SHARE * torque_knm
        if drag_kn > 0.0:
            margin = TRACKING_MARGIN_KN + WALL_DRAG_SHARE * drag_kn
        if g.stick_slip_std_knm is None:
            g = replace(g, stick_slip_std_knm=ss)
        if g.tracking_margin_kn is None:
            g = replace(g, tracking_margin_kn=margin)
    return g


class Agent:
    """SB3's ``predict`` interface, the one every agent of the evaluation harness has: the baselines
    (:class:`BaselineAgent`), trained SB3 and RLlib policies (:class:`~agents.SB3Agent`,
    :class:`~agents.RLlibAgent`). Subclasses implement :meth:`_act`."""

    name: ClassVar[str] = "agent"
    reference: ClassVar[str] = ""
    uses_observation: ClassVar[bool] = True  # False: the actions do not depend on the observations

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Actions (2,) or (N, 2) in the env's [-1, 1] action box for observations (12,) or (N, 12), and the
        recurrent ``state`` (passed through by feed-forward agents). ``episode_start`` marks the envs whose
        episode starts with this observation; ``deterministic`` as in SB3."""
        return self._act(observation, state, episode_start, deterministic)

    def _act(
        self, observation: Any, state: Any, episode_start: Any, deterministic: bool
    ) -> tuple[np.ndarray, Any]:  # pragma: no cover - abstract
        raise NotImplementedError

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Start new episodes in the envs where ``mask`` is True (all when None); nothing to reset for a
        feed-forward policy, kept for interface symmetry with the baselines."""


class BaselineAgent(Agent):
    """Base of the baseline controllers (SB3 ``predict`` interface, per-env state, episode resets).

    Subclasses implement :meth:`_new_state` (a dict of arrays of length n, the values a fresh episode starts
    with) and :meth:`_setpoints` (observations (n, 12) → WOB [N], RPM [rpm] arrays, updating the state in place).

    Args:
        config: the env's config, for the WOB and RPM setpoint ranges (default: ``DrillingEnvConfig()``).
    """

    name: ClassVar[str] = "baseline"

    def __init__(self, config: DrillingEnvConfig | None = None) -> None:
        self.config = config if config is not None else DrillingEnvConfig()
        self.label = self.name
        self.wob_range_n = tuple(float(v) for v in self.config.rig.wob_range_n)
        self.rpm_range = tuple(float(v) for v in self.config.rig.rpm_range)
        self.n_obs = len(obs_fields(self.config))
        self.n_envs = 0
        self.state: dict[str, np.ndarray] = {}

    # ------------------------------------------------------------------ SB3 interface
    def _act(
        self, observation: Any, state: Any, episode_start: Any, deterministic: bool
    ) -> tuple[np.ndarray, Any]:
        """``state`` is passed through (the controller keeps its own per-env state, reset where ``episode_start``
        is True); ``deterministic`` is accepted for SB3 compatibility."""
        obs = np.asarray(observation, dtype=np.float64)
        single = obs.ndim == 1
        obs2 = obs.reshape(-1, obs.shape[-1])
        if obs2.shape[1] != self.n_obs:
            raise ValueError(
                f"{type(self).__name__}.predict: observation must have {self.n_obs} values (the config's "
                f"observation layout), got {obs.shape}"
            )
        n = obs2.shape[0]
        if n != self.n_envs:
            self.n_envs = n
            self.state = self._new_state(n)
        elif episode_start is not None:
            mask = np.broadcast_to(np.asarray(episode_start, dtype=bool).reshape(-1), (n,))
            if mask.any():
                self.reset(mask)
        wob, rpm = self._setpoints(obs2)
        wob_lo, wob_hi = self.wob_range_n
        rpm_lo, rpm_hi = self.rpm_range
        wob = np.clip(wob, wob_lo, wob_hi)
        rpm = np.clip(rpm, rpm_lo, rpm_hi)
        action = np.clip(setpoints_to_action(wob, rpm, self.config), -1.0, 1.0)
        return (action[0] if single else action), state

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Start a new episode in the envs where ``mask`` is True (all when None)."""
        if self.n_envs == 0:
            return
        fresh = self._new_state(self.n_envs)
        if mask is None:
            self.state = fresh
            return
        for k, v in fresh.items():
            self.state[k][mask] = v[mask]

    # ------------------------------------------------------------------ to implement
    def _new_state(self, n: int) -> dict[str, np.ndarray]:
        return {}

    def _setpoints(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - abstract
        raise NotImplementedError

    # ------------------------------------------------------------------ helpers
    def _clip_wob(self, wob_n: np.ndarray, hi_n: float | None = None) -> np.ndarray:
        lo, hi = self.wob_range_n
        return np.clip(wob_n, lo, hi if hi_n is None else min(hi, hi_n))

    def _clip_rpm(self, rpm: np.ndarray, hi: float | None = None) -> np.ndarray:
        lo, top = self.rpm_range
        return np.clip(rpm, lo, top if hi is None else min(top, hi))

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


def apply_guards(
    g: DrillerGuards,
    obs: np.ndarray,
    wob_n: np.ndarray,
    rpm: np.ndarray,
    cooldown: np.ndarray,
    max_rpm: float = np.inf,
) -> np.ndarray:
    """Apply :class:`DrillerGuards` in place to the commanded setpoints ``wob_n`` [N] and ``rpm`` [rpm].

    ``cooldown`` (int array, steps left) is decremented and re-armed in place; ``max_rpm`` bounds the RPM the
    guards may raise to. Returns the mask of envs where a stick-slip or torque back-off fired this step.
    """
    cooldown -= 1
    np.maximum(cooldown, 0, out=cooldown)
    if g.torque_guard_knm is None or g.stick_slip_std_knm is None or g.tracking_margin_kn is None:
        raise ValueError(
            "apply_guards: a threshold is None (torque_guard_knm, stick_slip_std_knm or tracking_margin_kn): "
            "resolve the guards with guards_for(guards, config)"
        )
    ss = obs[:, I_TQ_STD] > g.stick_slip_std_knm
    tq = obs[:, I_TQ] > g.torque_guard_knm
    fire = (ss | tq) & (cooldown == 0)
    wob_n[fire] -= g.backoff_wob_kn * 1e3
    rpm[ss & fire] += g.backoff_rpm
    cooldown[fire] = g.cooldown_steps
    # autodriller at its feed limit: do not hold a WOB setpoint far above what the string actually carries
    cap = (obs[:, I_WOB] + g.tracking_margin_kn) * 1e3
    np.minimum(wob_n, cap, out=wob_n)
    np.minimum(rpm, max_rpm, out=rpm)
    if g.envelope_slope_rpm_per_kn > 0:
        need = g.envelope_rpm0 + g.envelope_slope_rpm_per_kn * wob_n / 1e3
        np.maximum(rpm, np.minimum(need, max_rpm), out=rpm)
        np.minimum(wob_n, (rpm - g.envelope_rpm0) / g.envelope_slope_rpm_per_kn * 1e3, out=wob_n)
    np.maximum(wob_n, g.min_wob_kn * 1e3, out=wob_n)
    if g.envelope_slope_rpm_per_kn > 0:  # the floor may need RPM above the line
        np.maximum(rpm, g.envelope_rpm0 + g.envelope_slope_rpm_per_kn * g.min_wob_kn, out=rpm)
    return fire


class StepTestAgent(BaselineAgent):
    """Base of the seekers that step the setpoints and judge each step by a windowed measurement (the step-test
    ROP seeker, the MSE founder-point controller): the settings both take, and the measurement window.

    A window is ``settle_steps`` control steps ignored after a change (the autodriller's and the Kalman filter's
    response time), then ``measure_steps`` steps accumulated; the state holds its step counter ``k``.

    Args:
        start_wob_kn, start_rpm: setpoints at the start of every episode. # [kN], [rpm]
        wob_step_kn: WOB step; None: :data:`WOB_STEP_OF_MARGIN` of the guards' tracking margin (8 kN on the
            lumped string's 12 kN; a larger step would be clipped by the tracking cap). # [kN]
        rpm_step: RPM step. # [rpm]
        settle_steps, measure_steps: steps ignored after a change, steps averaged.
        max_rpm: highest RPM used. # [rpm]
        guards: the driller's reflexes (:class:`DrillerGuards`; the torque guard from the config's limits).
        config: env config (setpoint ranges).
    """

    def __init__(
        self, start_wob_kn: float, start_rpm: float, wob_step_kn: float | None, rpm_step: float, settle_steps: int,
        measure_steps: int, max_rpm: float, guards: DrillerGuards | None, config: DrillingEnvConfig | None,
    ) -> None:  # fmt: skip
        super().__init__(config)
        if settle_steps < 0 or measure_steps < 1:
            raise ValueError(
                f"need settle_steps >= 0 and measure_steps >= 1, got {settle_steps}, {measure_steps}"
            )
        self.start_wob_kn, self.start_rpm = float(start_wob_kn), float(start_rpm)
        self.settle_steps, self.measure_steps = int(settle_steps), int(measure_steps)
        self.max_rpm = float(max_rpm)
        self.guards = guards_for(guards, self.config)  # thresholds left None read from the config
        if wob_step_kn is None:  # margin * 2 / 3: 12 * 2 / 3 is exactly 8.0 (the former default)
            wob_step_kn = float(self.guards.tracking_margin_kn) * 2.0 / 3.0  # type: ignore[arg-type]
        self.wob_step_kn, self.rpm_step = float(wob_step_kn), float(rpm_step)

    def _measure(self, obs: np.ndarray, terms: dict[str, Callable[[np.ndarray], np.ndarray]]) -> np.ndarray:
        """Add ``terms[key](obs)`` of the envs past their settling window to the accumulator ``state[key]`` and
        count the step; returns the mask of envs whose window is complete."""
        s = self.state
        k = s["k"]
        meas = k >= self.settle_steps
        for key, term in terms.items():
            s[key][meas] += term(obs[meas])
        k += 1
        return k >= self.settle_steps + self.measure_steps

    def _restart_window(self, rows: np.ndarray, accumulators: tuple[str, ...]) -> None:
        """A new measurement window in the envs of ``rows`` (mask): the counter and ``accumulators`` zeroed."""
        self.state["k"][rows] = 0
        for key in accumulators:
            self.state[key][rows] = 0.0
