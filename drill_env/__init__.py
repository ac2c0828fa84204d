"""drill_env: a Gymnasium environment and toolkit for drilling-control research.

Physics (RGD lumped axial–torsional model with a state-dependent delay), elongation-corrected depth and the
Kalman ROP estimator of Sui & Aadnøy (2025, Appl. Sci. 15(9), 4650, doi:10.3390/app15094650). Sub-packages ``params``, ``physics``,
``estimation`` and ``sensing`` never import gymnasium; importing ``drill_env`` registers the environments
(``drill_env/RopControl-v0`` and friends) without importing the env code.
"""

__version__ = "0.1.0"

from drill_env import cache as _cache

_cache.guard()  # a stale numba cache after an edit of a compiled callee is cleared before any kernel loads

MAX_EPISODE_STEPS = (
    1800  # the scenarios' 1800 s at the 1 s control period: the TimeLimit of every registered id
)
ENV_IDS = (
    "drill_env/RopControl-v0",
    "drill_env/RopControlRandom-v0",
    "drill_env/RopControlConnections-v0",
    "drill_env/RopControlDeviated-v0",
)


def _register() -> None:
    try:
        from gymnasium.envs.registration import register, registry
    except ImportError:  # pragma: no cover - gymnasium is a core dependency
        return
    for env_id, scenario in zip(ENV_IDS, ("default", "random", "connections", "deviated"), strict=True):
        if env_id in registry:
            continue
        register(
            id=env_id,
            entry_point="drill_env.envs.drilling:DrillingEnv",
            vector_entry_point="drill_env.envs.vector:DrillingVectorEnv",
            kwargs={"scenario": scenario},
            max_episode_steps=MAX_EPISODE_STEPS,
        )


_register()
