"""The console's session without a server: stepping, commands, hand-over to an agent, tasks, observers, a log."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from drill_env.console.frames import FRAME_KEYS, decode_frame, encode_frame
from drill_env.console.resolve import (
    DEVIATED_ENV_ID,
    observer_names,
    resolve_agent,
    resolve_observer,
    resolve_task,
    task_names,
)
from drill_env.console.session import ConsoleError, Job, Session, speed_value


def run_job(job: Job | None) -> None:
    """What the server does with a slow command, synchronously."""
    assert job is not None
    job.done(job.work())


def last(session: Session, key: str) -> float:
    return float(session.history[-1][FRAME_KEYS.index(key)])


@pytest.fixture()
def session() -> Session:
    s = Session(speed=math.inf)
    yield s
    s.close()


def test_resolvers_name_what_is_allowed():
    assert "default" in task_names() and DEVIATED_ENV_ID in task_names()
    assert resolve_task("hard_rock").name == "hard_rock"
    with pytest.raises(ValueError, match=r"task 'nope': unknown; choose a scenario \(default, "):
        resolve_task("nope")
    assert "rts" not in observer_names() and "ukf" in observer_names()  # the offline smoother is not causal
    assert resolve_observer("ukf") == "ukf"
    with pytest.raises(ValueError, match="observer 'rts': unknown; choose one of raw_diff_md"):
        resolve_observer("rts")
    with pytest.raises(ValueError, match="agent 'nope': neither a baseline"):
        resolve_agent("nope", resolve_task("default").make("kf_paper"))


def test_speed_values():
    assert speed_value("max") == math.inf and speed_value(10) == 10.0 and speed_value("2") == 2.0
    with pytest.raises(ConsoleError, match="speed '7': choose one of 1, 2, 5, 10, 30, 100, 300, max"):
        speed_value("7")


def test_the_wob_slider_moves_the_env_setpoint(session):
    for _ in range(3):
        session.advance()
    assert last(session, "wob_setpoint_kn") == pytest.approx(40.0)
    session.command({"cmd": "set", "wob_kn": 90.0, "id": 5})
    assert session.ack == 5 and session.ack_step == 3
    for _ in range(8):
        session.advance()
    # the env's own setpoint (after its 10 kN/s slew limit) follows the slider
    assert last(session, "wob_setpoint_kn") == pytest.approx(90.0)
    assert session.steps == 11 and session.state()["step"] == 11


def test_frames_round_trip_and_hello_is_json_without_nan(session):
    for _ in range(5):
        session.advance()
    frame = session.take_frame()
    assert frame is not None and session.take_frame() is None  # rows go out once
    (part,) = frame["parts"]
    assert part["n"] == 5 and part["rows"].shape == (5, len(FRAME_KEYS))
    assert part["rows"][:, FRAME_KEYS.index("time_s")].tolist() == [1.0, 2.0, 3.0, 4.0, 5.0]
    rows = part["rows"].copy()
    rows[0, 3] = np.nan  # a missing value travels as NaN and comes back as None in the columns
    data = encode_frame({"type": "frame", "parts": [{"gen": 0, "n": 5}], "state": frame["state"]}, [rows])
    assert (4 + int.from_bytes(data[:4], "little")) % 8 == 0  # the rows start 8-byte aligned (Float64Array)
    back = decode_frame(data)
    np.testing.assert_array_equal(back["parts"][0]["rows"], rows)
    assert back["parts"][0]["cols"][FRAME_KEYS[3]][0] is None and back["state"]["step"] == 5
    hello = session.hello()
    assert len(hello["cols"]["time_s"]) == 5 and "kf_paper" in hello["observers"]
    json.dumps(hello, allow_nan=False)  # NaN would break JSON.parse on the page


def test_bad_commands_are_one_line_errors(session):
    cases = [
        ({"cmd": "fly"}, "unknown command 'fly'"),
        ({"cmd": "set", "wob_kn": 500}, r"wob_kn 500: must be a number in \[10, 150\]"),
        ({"cmd": "set", "rpm": "x"}, r"rpm 'x': must be a number in \[40, 200\]"),
        ({"cmd": "reset", "seed": -1}, r"seed -1: must be an integer in \[0, 4294967295\]"),
        ({"cmd": "task", "name": "nope"}, "task 'nope': unknown"),
        ({"cmd": "observer", "spec": "nope"}, "observer 'nope': unknown"),
        ({"cmd": "replay", "path": "/no/such.csv"}, "log '/no/such.csv': no such file"),
        ({"cmd": "speed", "speed": 0}, "speed 0: choose one of"),
    ]
    for msg, text in cases:
        with pytest.raises(ValueError, match=text) as err:
            session.command(msg)
        assert "\n" not in str(err.value)
    session.busy = "building task x"
    with pytest.raises(ConsoleError, match=r"busy \(building task x\)"):
        session.command({"cmd": "reset", "seed": 1})
    session.command({"cmd": "pause"})  # still allowed while busy
    assert session.paused and not session.can_step()


def test_reset_with_a_seed_repeats_the_episode(session):
    def episode(seed: int) -> list:
        session.command({"cmd": "reset", "seed": seed})
        for _ in range(4):
            session.advance()
        return [float(r[FRAME_KEYS.index("rop_est_m_per_h")]) for r in session.history]

    a, b, c = episode(3), episode(4), episode(3)
    assert a == c and a != b
    assert session.state()["seed"] == 3 and session.state()["episode"] == 4


def test_step_pause_and_episode_end(session):
    session.command({"cmd": "step"})
    assert session.paused and session.steps == 1
    session.command({"cmd": "run"})
    session.command({"cmd": "set", "wob_kn": 150.0, "rpm": 40.0})  # drives into a torque trip
    session.command({"cmd": "pause_at_end", "value": True})
    episode = session.sim.episode
    for _ in range(2000):
        if session.paused:
            break
        session.advance()
    assert session.paused and session.sim.episode == episode + 1
    assert any("ended after" in e for e in session.events)
    assert len(session.history) == 0  # the charts start over with the new episode
    parts = session.take_frame()["parts"]
    assert [p["gen"] for p in parts][-1] == session.generation - 1  # the old episode's last rows still go out


def test_agent_drives_and_the_slider_takes_back(session):
    run_job(session.command({"cmd": "agent", "spec": "constant_best"}))
    assert session.state()["mode"] == "agent" and session.state()["agent"] == "constant_best"
    for _ in range(15):
        session.advance()
    assert last(session, "wob_setpoint_kn") == pytest.approx(122.0)  # the agent's 122 kN, 160 rpm
    assert session.wob_kn == pytest.approx(122.0) and session.rpm == pytest.approx(160.0)
    session.command({"cmd": "set", "wob_kn": 60.0})
    assert session.state()["mode"] == "manual" and session.agent is None
    for _ in range(8):
        session.advance()
    assert last(session, "wob_setpoint_kn") == pytest.approx(60.0)


def test_switching_task_and_observer_builds_a_new_env(session):
    run_job(session.command({"cmd": "observer", "spec": "alpha_beta"}))
    assert (
        session.state()["observer"] == "alpha_beta"
        and session.sim.env.unwrapped.config.estimator == "alpha_beta"
    )
    run_job(session.command({"cmd": "task", "name": "hard_rock"}))
    st = session.state()
    assert st["task"] == "hard_rock" and st["observer"] == "alpha_beta"
    session.advance()
    assert last(session, "rock_energy_mpa") == pytest.approx(110.0)
    assert "uniform" in session.state()["layer"]


def test_replay_of_the_shipped_log_plays_its_rows():
    s = Session(speed=math.inf)
    try:
        run_job(s.replay_job("pdc_sample1", None))
        st = s.state()
        assert st["source"] == "log" and st["log"]["n"] == 5198
        for _ in range(2000):
            s.advance()
        rows = np.array(s.history, dtype=float)
        est = rows[:, FRAME_KEYS.index("rop_est_m_per_h")]
        assert np.isfinite(est).sum() > 100  # the observer's estimate on the on-bottom rows
        assert np.isfinite(rows[:, FRAME_KEYS.index("hookload_kn")]).all()
        assert np.isnan(rows[:, FRAME_KEYS.index("wob_true_kn")]).all()  # a real log has no truth
        with pytest.raises(ConsoleError, match="setpoints drive the simulator"):
            s.command({"cmd": "set", "wob_kn": 50})
        s.command({"cmd": "sim"})
        assert s.state()["source"] == "sim"
    finally:
        s.close()


def test_outside_observers_and_agents_by_import_path() -> None:
    """``module:Class`` works in the console as everywhere else (drill_env.plugins)."""
    path = "drill_env.estimation.observers.response:ResponseRLS"
    assert resolve_observer(path) == path
    with pytest.raises(ValueError, match=r"observer 'no_such_mod:X': unknown; .*module:Class"):
        resolve_observer("no_such_mod:X")
    agent = resolve_agent("agents.simple:ConstantSetpointAgent", resolve_task("default").make("kf_paper"))
    assert agent.label == "ConstantSetpointAgent" and hasattr(agent, "predict")
