"""Evaluation harness: metrics, regret pairing, confidence intervals, output files."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

pytest.importorskip("stable_baselines3", reason="needs stable-baselines3 and torch (extra `train`)")

from drill_env.envs.config import Scenario
from training.evaluate import evaluate, markdown_table, parse_agent, t_interval

SHORT = {"scenario": Scenario(name="short", duration_s=60.0)}


def test_t_interval() -> None:
    x = np.array([1.0, 2.0, 4.0, 7.0])
    m, h = t_interval(x)
    lo, hi = stats.t.interval(0.95, 3, loc=x.mean(), scale=stats.sem(x))
    assert m == pytest.approx(3.5) and h == pytest.approx((hi - lo) / 2)
    assert math.isnan(t_interval(np.array([2.0]))[1])


def test_evaluate_writes_table_and_figures(tmp_path: Path) -> None:
    rows = evaluate(["constant", "rop_seeker", "rnd=random"], n_seeds=3, seed_base=7, out=tmp_path,
                    env_kwargs=SHORT, progress=False)  # fmt: skip
    by = {r["agent"]: r for r in rows}
    assert set(by) == {"constant", "rop_seeker", "rnd"}
    assert by["constant"]["regret_m_per_h"] == 0.0  # open loop: the estimate cannot matter
    assert by["rnd"]["regret_m_per_h"] == 0.0  # same seed, same random actions
    for r in rows:
        assert r["rop_true_m_per_h"] > 0 and math.isfinite(r["rop_true_m_per_h_ci95"])
        assert 0.0 <= r["stick_slip_fraction"] <= 1.0
        assert r["episode_s"] == pytest.approx(60.0)
        # footage rate over the window = metres / duration
        assert r["metres_drilled"] == pytest.approx(r["rop_true_m_per_h"] * 60.0 / 3600.0)
    for name in (
        "results.csv",
        "results.md",
        "per_episode.csv",
        "summary.json",
        "rop_bars.png",
        "trajectories.png",
    ):
        assert (tmp_path / name).is_file(), name
    with (tmp_path / "per_episode.csv").open() as fh:
        per = list(csv.DictReader(fh))
    assert len(per) == 9 and {p["seed"] for p in per} == {"7", "8", "9"}
    md = (tmp_path / "results.md").read_text()
    assert "| rop_seeker |" in md and "held-out seeds" in md
    assert markdown_table(rows).count("\n") == 2 + len(rows)


def test_parse_agent_errors(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="neither a baseline"):
        parse_agent("no_such_agent")
    assert parse_agent("x=constant").label == "x"
    assert parse_agent("constant").uses_observation is False


def test_env_kwargs_observation_and_reserved(tmp_path: Path) -> None:
    """``observation`` is what the agents see (the harness no longer passes its own as well); the harness's own
    options and bad modes are refused by name."""
    rows = evaluate(["constant"], n_seeds=2, seed_base=3, env_kwargs={**SHORT, "observation": "measured"},
                    progress=False, figures=False, regret=True)  # fmt: skip
    assert rows[0]["n_seeds"] == 2 and rows[0]["rop_true_m_per_h"] > 0
    with pytest.raises(ValueError, match="observation must be one of"):
        evaluate(["constant"], n_seeds=1, env_kwargs={"observation": "raw"}, progress=False)
    with pytest.raises(ValueError, match="num_envs"):
        evaluate(["constant"], n_seeds=1, env_kwargs={"num_envs": 4}, progress=False)
    with pytest.raises(ValueError, match="unknown environment option"):
        evaluate(["constant"], n_seeds=1, env_kwargs={"not_an_option": 1}, progress=False)


def test_bootstrap_interval_stays_in_the_data_range() -> None:
    from training.evaluate import bootstrap_interval

    x = np.array([0.0, 30.0])  # two seeds: the t-interval is 15 ± 190, far below zero
    m, lo, hi = bootstrap_interval(x)
    assert m == 15.0 and 0.0 <= lo < m < hi <= 30.0
    assert t_interval(x)[0] - t_interval(x)[1] < 0.0
    rng = np.random.default_rng(1)
    y = rng.normal(10.0, 2.0, 400)
    _, lo, hi = bootstrap_interval(y)
    h = t_interval(y)[1]
    assert (hi - lo) / 2 == pytest.approx(h, rel=0.15)  # large n: close to the t-interval


def _table(path: Path, drop: str = "seconds") -> list[dict]:
    with path.open(newline="") as fh:
        return [{k: v for k, v in r.items() if k != drop} for r in csv.DictReader(fh)]


def test_evaluation_killed_mid_grid_recomputes_only_the_missing_cells(tmp_path: Path, monkeypatch) -> None:
    """6 cells (3 agents x estimated/true observation); the run dies after 3; the same call again computes the
    other 3 and writes the tables of an uninterrupted run (``seconds``, a timing, aside). Changed seeds or a
    changed model file reuse nothing."""
    import training.evaluate as ev

    real = ev.run_episodes
    calls: list[str] = []

    def counting(agent, *a, **k):  # type: ignore[no-untyped-def]
        if calls and len(calls) == limit[0]:
            raise KeyboardInterrupt
        calls.append(type(agent).__name__)
        return real(agent, *a, **k)

    limit = [3]
    monkeypatch.setattr(ev, "run_episodes", counting)
    kw = dict(n_seeds=2, env_kwargs=SHORT, progress=False, figures=False)
    agents = ["constant", "rop_seeker", "random"]
    with pytest.raises(KeyboardInterrupt):
        evaluate(agents, out=tmp_path / "run", **kw)
    assert len(list((tmp_path / "run" / "cells").glob("*.pkl"))) == 3
    calls.clear()
    limit[0] = -1
    evaluate(agents, out=tmp_path / "run", **kw)
    assert len(calls) == 3
    evaluate(agents, out=tmp_path / "ref", **kw)
    for name in ("results.csv", "per_episode.csv"):
        assert _table(tmp_path / "run" / name) == _table(tmp_path / "ref" / name), name
    calls.clear()
    evaluate(agents, out=tmp_path / "run", **{**kw, "n_seeds": 3})
    assert len(calls) == 6  # other seeds: nothing reused


def test_a_changed_model_file_changes_the_cell(tmp_path: Path) -> None:
    from training.evaluate import describe_cell

    model = tmp_path / "m" / "model.zip"
    model.parent.mkdir()
    model.write_bytes(b"one")
    a = parse_agent(f"ppo={model}")
    model.write_bytes(b"two")
    b = parse_agent(f"ppo={model}")
    assert a.source != b.source and str(model.resolve()) in a.source
    from drill_env.cellstore import cell_key

    cell = (a, None, "id", [1], "estimated", {}, True)
    assert cell_key(describe_cell, describe_cell(cell)) != cell_key(
        describe_cell, describe_cell((b, *cell[1:]))
    )
    assert parse_agent("constant").source == "baseline constant"
