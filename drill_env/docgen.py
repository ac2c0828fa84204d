"""Tables of the docs computed from the code itself: the registered env ids, scenarios, observation rows and
``info`` fields. Rendered into ``<!-- generated: NAME -->`` blocks by :mod:`drill_env.published`, so the docs
cannot disagree with the registry or the field tables."""

from __future__ import annotations

from drill_env.published import generator


def _md_table(columns: list[str], rows: list[list[str]]) -> str:
    out = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    out += ["| " + " | ".join(str(c).replace("|", "\\|") for c in r) + " |" for r in rows]
    return "\n".join(out)


@generator("env_ids")
def env_ids() -> str:
    """Registered env ids with their scenario, string model, control period and episode length."""
    import gymnasium as gym

    import drill_env
    from drill_env.envs.config import DrillingEnvConfig, get_scenario

    rows = []
    for env_id in drill_env.ENV_IDS:
        spec = gym.spec(env_id)
        scenario = spec.kwargs.get("scenario", "default")
        cfg = DrillingEnvConfig.for_scenario(scenario)
        sc = get_scenario(scenario)
        steps = spec.max_episode_steps
        rows.append(
            [
                f"`{env_id}`",
                f"`{scenario}`",
                cfg.string_model,
                f"{cfg.control_period_s:g} s",
                f"{sc.duration_s:g} s" + (f" ({steps} steps)" if steps else ""),
            ]
        )
    return _md_table(["env id", "scenario", "string", "step", "episode"], rows)


@generator("scenarios")
def scenarios() -> str:
    """Every named scenario: formation, randomisation, connections, episode length, what the rig changes."""
    from drill_env.envs.config import ESTIMATION_PRESETS, SCENARIOS

    rows = []
    for name, sc in SCENARIOS.items():
        form = (
            "random per reset"
            if sc.formation is None or sc.randomize
            else f"{len(sc.formation.layers)} layers"
        )
        conn = f"every {sc.connection_interval_s:g} s" if sc.connection_interval_s > 0 else "none"
        preset = ", ".join(f"`{k}`" for k in ESTIMATION_PRESETS.get(name, {})) or "—"
        rows.append([f"`{name}`", form, conn, f"{sc.duration_s:g} s", preset])
    return _md_table(["scenario", "formation", "connections", "episode", "config fields it sets"], rows)


@generator("observation")
def observation() -> str:
    """Observation rows: index, name, unit, bounds (the downhole rows only with a downhole sub)."""
    from drill_env.envs.observation import OBS_FIELDS, OBS_FIELDS_DOWNHOLE

    rows = []
    for i, (name, unit, low, high) in enumerate(OBS_FIELDS + OBS_FIELDS_DOWNHOLE):
        note = " (downhole sub only)" if i >= len(OBS_FIELDS) else ""
        rows.append([str(i), f"`{name}`{note}", unit, f"{low:g}", f"{high:g}"])
    return _md_table(["row", "name", "unit", "low", "high"], rows)


@generator("info_fields")
def info_fields() -> str:
    """Every ``info`` key with its type, unit and meaning."""
    from drill_env.envs.info import INFO_FIELDS

    rows = [[f"`{k}`", t, u, m] for k, t, u, m in INFO_FIELDS]
    return _md_table(["key", "type", "unit", "meaning"], rows)
