"""Distributed string: modes, waves, lumped limit, energy (docs/physics.md §D.5, §D.6)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from drill_env.params import BitParams, LumpedModel, lumped_from_geometry, reference_rgd_string
from drill_env.params.geometry import physics_d5_string
from drill_env.physics import simulate_lumped
from drill_env.physics.distributed import step_batch_distributed
from drill_env.physics.distributed_check import (
    closed_form_frequencies,
    courant_dt_s,
    discrete_energy,
    discrete_frequencies,
    max_stable_dt_s,
    mechanical_energy,
)
from drill_env.physics.distributed_params import DistributedConfig, build_distributed
from drill_env.physics.distributed_sim import simulate_distributed
from drill_env.physics.distributed_state import DistributedState, set_steady_state, stack_models
from drill_env.physics.wellbore_friction import Wellbore

D5_AXIAL = (0.2225, 0.6836, 1.1719)  # [Hz] docs/physics.md §D.5
D5_TORSIONAL = (0.1344, 0.4168, 0.7199)  # [Hz]
DT = 2e-3  # [s]
UNDAMPED = DistributedConfig(axial_damping_ratio=0.0, torsional_damping_ratio=0.0)


def _free_string(config: DistributedConfig = UNDAMPED):  # type: ignore[no-untyped-def]
    m = build_distributed(physics_d5_string(), wellbore=Wellbore.frictionless(), config=config)
    params, grid = stack_models([m])
    st = DistributedState.for_models([m])
    set_steady_state(st, 0, m, top_speed_m_per_s=0.0, rotary_speed_rad_per_s=0.0, rock_energy_pa=None,
                     clearance_m=50.0)  # fmt: skip
    return m, params, grid, st


def _run(st, params, grid, n_steps, v_top=0.0, om_top=0.0, record_every=1):  # type: ignore[no-untyped-def]
    return step_batch_distributed(st, params, grid, rock_energy_pa=np.array([1e8]), top_speed_m_per_s=np.array([v_top]),
                                  rotary_speed_rad_per_s=np.array([om_top]), dt_s=DT, n_steps=n_steps,
                                  record_every=record_every)[0]  # fmt: skip


def test_closed_form_reproduces_physics_d5() -> None:
    s = physics_d5_string()
    np.testing.assert_allclose(closed_form_frequencies(s, "axial"), D5_AXIAL, rtol=1e-3)
    np.testing.assert_allclose(
        closed_form_frequencies(s, "torsional"), D5_TORSIONAL, rtol=1e-3
    )  # §D.5 prints 4 truncated digits


def test_discrete_frequencies_within_one_percent_at_default_count() -> None:
    m = build_distributed(physics_d5_string())
    assert m.n_elements == 167  # 30 m pipe elements, 28.6 m collar elements
    np.testing.assert_allclose(discrete_frequencies(m, "axial"), D5_AXIAL, rtol=0.01)
    np.testing.assert_allclose(discrete_frequencies(m, "torsional"), D5_TORSIONAL, rtol=0.01)


def _peaks(signal: np.ndarray, dt: float, near: tuple[float, ...]) -> list[float]:
    x = (signal - signal.mean()) * np.hanning(signal.size)
    nfft = 1 << 22
    spec = np.abs(np.fft.rfft(x, nfft))
    f = np.fft.rfftfreq(nfft, dt)
    out = []
    for f0 in near:
        k = np.nonzero((f > 0.8 * f0) & (f < 1.2 * f0))[0]
        out.append(float(f[k[np.argmax(spec[k])]]))
    return out


def test_simulated_free_vibration_frequencies() -> None:
    """The compiled kernel itself rings at the closed-form frequencies (bit off bottom, no damping)."""
    m, params, grid, st = _free_string()
    n = m.n_elements
    st.v[0, n] = 0.2  # axial and torsional kick of the bit
    st.omega[0, n] = 5.0
    rec = _run(st, params, grid, 200_000, record_every=5)  # 400 s
    fa = _peaks(rec[:, 1], 5 * DT, D5_AXIAL)
    ft = _peaks(rec[:, 3], 5 * DT, D5_TORSIONAL)
    np.testing.assert_allclose(fa, D5_AXIAL, rtol=0.01)
    np.testing.assert_allclose(ft, D5_TORSIONAL, rtol=0.01)


@pytest.mark.parametrize("kind", ["axial", "torsional"])
def test_pulse_travel_time(kind: str) -> None:
    """A step of the top speed reaches the bit after L/c, within 2 %.

    The front crosses the pipe-to-collar joint with the transmission 2 Z_p/(Z_p + Z_c) (impedances ρ c A or
    ρ c J) and doubles at the free bit; the arrival is where the bit speed passes half of that first step.
    """
    _, params, grid, st = _free_string()
    s = physics_d5_string()
    collar, pipe = s.sections
    if kind == "axial":
        c = np.sqrt(2.07e11 / 7850.0)
        zp, zc = pipe.steel_area_m2, collar.steel_area_m2
        rec = _run(st, params, grid, 1000, v_top=0.01)
        sig, amp0 = rec[:, 1], 0.01
    else:
        c = np.sqrt(7.96e10 / 7850.0)
        zp, zc = pipe.polar_moment_m4, collar.polar_moment_m4
        rec = _run(st, params, grid, 1500, om_top=1.0)
        sig, amp0 = rec[:, 3], 1.0
    first_step = 2.0 * 2.0 * zp / (zp + zc) * amp0
    t = (np.arange(sig.size) + 1) * DT
    assert sig[-1] > first_step  # the later reflections build the speed further up
    arrival = float(t[np.argmax(sig > 0.5 * first_step)])
    assert arrival == pytest.approx(s.length_m / c, rel=0.02)
    assert np.max(np.abs(sig[t < 0.9 * s.length_m / c])) < 1e-3 * amp0  # nothing arrives early


def test_stability_bound_is_the_courant_limit() -> None:
    m = build_distributed(physics_d5_string(), config=UNDAMPED)
    dt_max = max_stable_dt_s(m, 1e6, 1.0)
    assert 0.9 * courant_dt_s(m) < dt_max <= courant_dt_s(m) * 1.0001
    # beyond the bound the explicit scheme really blows up, inside it does not
    for factor, ok in ((0.98, True), (1.3, False)):
        _, params, grid, st = _free_string()
        st.v[0, 5] = 1e-3
        step_batch_distributed(st, params, grid, rock_energy_pa=np.array([1e6]), top_speed_m_per_s=np.array([0.0]),
                               rotary_speed_rad_per_s=np.array([0.0]), dt_s=factor * dt_max, n_steps=20_000)  # fmt: skip
        assert (np.max(np.abs(st.v)) < 1.0) == ok


def test_one_element_is_the_lumped_model() -> None:
    """N = 1, rigid BHA, relative damping: M = M_b + m/3 and the same trajectories as simulate_lumped."""
    s = reference_rgd_string()
    lm = LumpedModel(string=lumped_from_geometry(s), bit=BitParams())
    m = build_distributed(s, config=DistributedConfig(n_elements=1, bha="rigid", damping="internal"),
                          wellbore=Wellbore.frictionless())  # fmt: skip
    assert m.node["m"][1] == pytest.approx(lm.string.mass_kg, rel=1e-12)
    assert m.node["j"][1] == pytest.approx(lm.string.inertia_kg_m2, rel=1e-12)
    assert m.element["ca"][0] == pytest.approx(lm.string.axial_damping_n_s_per_m, rel=1e-12)
    for eps, om, dur in ((110e6, 10.0, 2.0), (50e6, 15.0, 20.0)):  # stick-slip (short: chaotic) and stable
        kw = dict(duration_s=dur, dt_s=1e-3, top_speed_m_per_s=0.01, rotary_speed_rad_per_s=om, rock_energy_pa=eps,
                  axial_kick_m=1e-4)  # fmt: skip
        a = simulate_lumped(params=lm, **kw)  # type: ignore[arg-type]
        b = simulate_distributed(model=m, **kw)  # type: ignore[arg-type]
        for fa, fb in (("v", "v"), ("omega", "omega"), ("wob", "wob"), ("tob", "tob")):
            x, y = getattr(a, fa), getattr(b, fb)
            assert np.max(np.abs(x - y)) <= 1e-7 * np.max(np.abs(x)), fa
        np.testing.assert_allclose(b.hookload[1:], a.hookload_n[1:], rtol=1e-7)
        # the bit sits lower by the stretch difference only (lumped: W_s/K_a, distributed: exact half weight)
        off = b.x - a.x
        assert np.ptp(off) < 1e-9


def test_energy_conserved_without_friction_and_damping() -> None:
    """100 s free vibration: the scheme's invariant to 1e-9, the plain energy within 1 % and no drift (1e-3)."""
    m, params, grid, st = _free_string()
    e_static = mechanical_energy(m, st, 0)
    n = m.n_elements
    sn = (m.md_nodes_m - m.md_nodes_m[0]) / m.length_m
    st.v[0, : n + 1] = 0.1 * np.sin(0.5 * np.pi * sn) + 0.05 * np.sin(1.5 * np.pi * sn)
    st.omega[0, : n + 1] = 2.0 * np.sin(0.5 * np.pi * sn)
    inv, raw = [], []
    for _ in range(100):
        _run(st, params, grid, 499, record_every=0)
        before = st.copy()
        _run(st, params, grid, 1, record_every=0)
        inv.append(discrete_energy(m, before, st, 0) - e_static)
        raw.append(mechanical_energy(m, st, 0) - e_static)
    inv_a, raw_a = np.array(inv), np.array(raw)
    assert inv_a[0] > 100.0
    assert np.ptp(inv_a) / inv_a[0] < 1e-9
    assert np.ptp(raw_a) / raw_a[0] < 0.01
    assert abs(raw_a[-10:].mean() - raw_a[:10].mean()) / raw_a[0] < 1e-3


def test_batch_equals_single_strings() -> None:
    """Strings of different N in one batch advance exactly as they do alone."""
    models = [
        build_distributed(physics_d5_string(), config=DistributedConfig(element_length_m=L)) for L in (30, 60)
    ]
    models.append(build_distributed(reference_rgd_string()))
    params, grid = stack_models(models)
    st = DistributedState.for_models(models)
    kw = dict(top_speed_m_per_s=0.005, rotary_speed_rad_per_s=8.0, rock_energy_pa=80e6)
    for i, m in enumerate(models):
        set_steady_state(st, i, m, **kw)  # type: ignore[arg-type]
    step_batch_distributed(st, params, grid, rock_energy_pa=np.full(3, 80e6), top_speed_m_per_s=np.full(3, 0.005),
                           rotary_speed_rad_per_s=np.full(3, 8.0), dt_s=1e-3, n_steps=3000)  # fmt: skip
    for i, m in enumerate(models):
        r = simulate_distributed(model=m, duration_s=3.0, dt_s=1e-3, record_every=3000, **kw)  # type: ignore[arg-type]
        n = m.n_elements
        assert st.u[i, n] == r.x[-1]
        assert st.omega[i, n] == r.omega[-1]
        assert st.rec[i]["hookload"] == r.hookload[-1]


def test_frequency_convergence_is_second_order() -> None:
    """Halving the element length divides the frequency error by about 4 (lumped-mass finite differences)."""
    s = physics_d5_string()
    exact = closed_form_frequencies(s, "axial")
    errs = [abs(discrete_frequencies(build_distributed(s, config=DistributedConfig(element_length_m=L)))[2] / exact[2]
                - 1.0) for L in (200.0, 100.0, 50.0)]  # fmt: skip
    for a, b in itertools.pairwise(errs):
        assert 3.0 < a / b < 5.0


@pytest.mark.slow
def test_travel_time_converges_in_dt() -> None:
    """The pulse arrival error shrinks with dt and stays within 2 % from dt = 4 ms down to 0.25 ms."""
    s = physics_d5_string()
    collar, pipe = s.sections
    c = np.sqrt(2.07e11 / 7850.0)
    first = 4.0 * pipe.steel_area_m2 / (pipe.steel_area_m2 + collar.steel_area_m2)
    errs = []
    for dt in (4e-3, 1e-3, 0.25e-3):
        _, params, grid, st = _free_string()
        rec = step_batch_distributed(st, params, grid, rock_energy_pa=np.array([1e8]), top_speed_m_per_s=np.array([0.01]),
                                     rotary_speed_rad_per_s=np.array([0.0]), dt_s=dt, n_steps=int(1.5 / dt),
                                     record_every=1)[0]  # fmt: skip
        t = (np.arange(rec.shape[0]) + 1) * dt
        errs.append(abs(t[np.argmax(rec[:, 1] / 0.01 > 0.5 * first)] / (s.length_m / c) - 1.0))
    assert errs[0] > errs[1] > errs[2]
    assert max(errs) < 0.02


def test_parallel_kernel_equals_serial() -> None:
    models = [
        build_distributed(physics_d5_string(), config=DistributedConfig(element_length_m=L)) for L in (30, 45)
    ]
    params, grid = stack_models(models)
    states = []
    for parallel in (False, True):
        st = DistributedState.for_models(models)
        for i, m in enumerate(models):
            set_steady_state(
                st, i, m, top_speed_m_per_s=0.003, rotary_speed_rad_per_s=3.0, rock_energy_pa=110e6
            )
        step_batch_distributed(st, params, grid, rock_energy_pa=np.full(2, 110e6), top_speed_m_per_s=np.full(2, 0.003),
                               rotary_speed_rad_per_s=np.full(2, 3.0), dt_s=DT, n_steps=5000, parallel=parallel)  # fmt: skip
        states.append(st)
    np.testing.assert_array_equal(states[0].u, states[1].u)
    np.testing.assert_array_equal(states[0].omega, states[1].omega)
    np.testing.assert_array_equal(states[0].rec, states[1].rec)


def test_hook_load_sees_a_bit_event_after_the_travel_time() -> None:
    """A velocity kick of the bit reaches the hook load only after L/c (docs/physics.md §D.3: the rig sees the bit late)."""
    m, params, grid, st = _free_string()
    hook0 = float(st.rec[0]["hookload"])
    st.v[0, m.n_elements] = 0.05
    rec = _run(st, params, grid, 1000)
    t = (np.arange(rec.shape[0]) + 1) * DT
    d = np.abs(rec[:, 6] - hook0)
    travel = physics_d5_string().length_m / np.sqrt(2.07e11 / 7850.0)
    assert np.max(d[t < 0.9 * travel]) < 1e-3 * np.max(d)  # nothing before the wave (up to dispersion)
    assert float(t[np.argmax(d > 0.5 * np.max(d))]) == pytest.approx(travel, rel=0.02)
