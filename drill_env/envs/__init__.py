"""Gymnasium environments (the only sub-package that imports gymnasium, with ``drill_env.__init__``'s registration).

* :class:`DrillingEnv` — ``gym.make("drill_env/RopControl-v0")`` (fixed default scenario) and
  ``"drill_env/RopControlRandom-v0"`` (domain-randomised per reset), ``"drill_env/RopControlConnections-v0"``.
* :class:`DrillingVectorEnv` — the native vector env (``gym.make_vec(..., vectorization_mode="vector_entry_point")``).
* :class:`DrillingEnvConfig`, :class:`Scenario`, :data:`SCENARIOS`, :class:`RewardWeights`, :class:`DrillingEconomics`,
  :class:`DomainRandomization` (``gym.make(id, randomization=...)``).
"""

from drill_env.envs.batch import BatchDrillingSim
from drill_env.envs.config import (
    SCENARIOS,
    DrillingEconomics,
    DrillingEnvConfig,
    RewardWeights,
    Scenario,
    get_scenario,
)
from drill_env.envs.drilling import DrillingEnv
from drill_env.envs.info import INFO_FIELDS, INFO_KEYS, PHASE_NAMES
from drill_env.envs.observation import OBS_FIELDS, OBS_FIELDS_DOWNHOLE, obs_fields, obs_index
from drill_env.envs.randomization import DomainRandomization
from drill_env.envs.rewards import REWARD_TERMS
from drill_env.envs.spaces import observation_space, rescale, setpoints_to_action
from drill_env.envs.vector import DrillingVectorEnv

__all__ = [
    "INFO_FIELDS",
    "INFO_KEYS",
    "OBS_FIELDS",
    "OBS_FIELDS_DOWNHOLE",
    "PHASE_NAMES",
    "REWARD_TERMS",
    "SCENARIOS",
    "BatchDrillingSim",
    "DomainRandomization",
    "DrillingEconomics",
    "DrillingEnv",
    "DrillingEnvConfig",
    "DrillingVectorEnv",
    "RewardWeights",
    "Scenario",
    "get_scenario",
    "obs_fields",
    "obs_index",
    "observation_space",
    "rescale",
    "setpoints_to_action",
]
