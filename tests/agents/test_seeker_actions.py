"""The seekers' actions on the default (lumped) rig and the non-deviated scenarios are bit-identical to a recording.

``tests/data/golden/seeker_actions.npz`` holds, per case (controller × env × scenario × seed), the observations of a
closed-loop run of :data:`N_STEPS` steps and the actions the controller returned. The test replays the recorded
observations through a fresh controller (open loop: the controller is a deterministic function of its observations
and its config, so no env is stepped) and asserts the same actions, bit for bit. Recorded before issue 18 item 7
(the guards' rig-dependent thresholds and the seekers' steps read from the config) with
``python tests/agents/test_seeker_actions.py --record``; record again only for a change meant to change what the
seekers do on these rigs, and say so in the commit.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from drill_env.rig.params import RigParams

DATA = Path(__file__).resolve().parents[1] / "data" / "golden" / "seeker_actions.npz"
N_STEPS = 300
CONTROLLERS = ("rop_seeker", "extremum_seeking", "extremum_seeking_mse", "mse_founder")
#: (case label, env id, gym.make kwargs, seed)
RUNS: tuple[tuple[str, str, dict[str, Any], int], ...] = (
    ("default_s0", "drill_env/RopControl-v0", {}, 0),
    ("default_s1", "drill_env/RopControl-v0", {}, 1),
    ("hard_rock", "drill_env/RopControl-v0", {"scenario": "hard_rock"}, 2),
    ("soft_rock", "drill_env/RopControl-v0", {"scenario": "soft_rock"}, 3),
    ("rig_1hz", "drill_env/RopControl-v0", {"scenario": "rig_1hz"}, 4),
    ("random", "drill_env/RopControlRandom-v0", {}, 5),
    (
        "torque_10knm",
        "drill_env/RopControl-v0",
        {"rig": RigParams(torque_limit_nm=10e3)},
        6,
    ),  # the torque guard
)


def _config(env_id: str, kwargs: dict[str, Any]):
    import gymnasium as gym

    import drill_env  # noqa: F401  (registers the env ids)

    env = gym.make(env_id, **kwargs)
    return env, env.unwrapped.config


def record_case(controller: str, env_id: str, kwargs: dict[str, Any], seed: int) -> dict[str, np.ndarray]:
    """Observations (N_STEPS, n_obs) fed to ``controller`` in a closed-loop run and its actions (N_STEPS, 2)."""
    import agents

    env, cfg = _config(env_id, kwargs)
    agent = agents.make_baseline(controller, config=cfg)
    obs, _ = env.reset(seed=seed)
    seen, acts = [], []
    for k in range(N_STEPS):
        action, _ = agent.predict(obs[None], episode_start=np.array([k == 0]), deterministic=True)
        seen.append(obs)
        acts.append(action[0])
        obs, _, term, trunc, _ = env.step(action[0])
        if term or trunc:
            break
    env.close()
    return {"obs": np.asarray(seen), "actions": np.asarray(acts)}


def replay(controller: str, env_id: str, kwargs: dict[str, Any], obs: np.ndarray) -> np.ndarray:
    """The actions of a fresh ``controller`` fed the observations ``obs`` one step at a time."""
    import agents

    env, cfg = _config(env_id, kwargs)
    env.close()
    agent = agents.make_baseline(controller, config=cfg)
    out = [
        agent.predict(o[None], episode_start=np.array([k == 0]), deterministic=True)[0][0]
        for k, o in enumerate(obs)
    ]
    return np.asarray(out)


CASES = [(c, *run) for c in CONTROLLERS for run in RUNS]


@pytest.fixture(scope="module")
def recorded() -> dict[str, np.ndarray]:
    with np.load(DATA) as z:
        return {k: z[k] for k in z.files}


@pytest.mark.parametrize(("controller", "label", "env_id", "kwargs", "seed"), CASES, ids=lambda v: str(v))
def test_actions_bit_identical(
    recorded: dict[str, np.ndarray],
    controller: str,
    label: str,
    env_id: str,
    kwargs: dict[str, Any],
    seed: int,
) -> None:
    obs = recorded[f"{controller}/{label}/obs"]
    want = recorded[f"{controller}/{label}/actions"]
    got = replay(controller, env_id, kwargs, obs)
    assert got.dtype == want.dtype
    np.testing.assert_array_equal(got, want)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--record", action="store_true", help="run the cases and write " + DATA.name)
    args = ap.parse_args(argv)
    if not args.record:
        ap.print_help()
        return 0
    out: dict[str, np.ndarray] = {}
    for controller, label, env_id, kwargs, seed in CASES:
        r = record_case(controller, env_id, kwargs, seed)
        out[f"{controller}/{label}/obs"] = r["obs"]
        out[f"{controller}/{label}/actions"] = r["actions"]
        print(f"{controller:22s} {label:12s} {len(r['actions'])} steps")
    DATA.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(DATA, **out)
    print(f"wrote {DATA} ({DATA.stat().st_size / 1e3:.0f} kB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
