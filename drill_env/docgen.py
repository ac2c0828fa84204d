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
    """Observation rows (drill_env.envs.observation.OBS_TABLE): index, name, unit, meaning, bounds, the stage that
    writes the row (the downhole rows only with a downhole sub); every row: NaN/inf → 0, clipped to its bounds."""
    from drill_env.envs.observation import OBS_TABLE, OBS_TABLE_DOWNHOLE

    rows = []
    for i, f in enumerate(OBS_TABLE + OBS_TABLE_DOWNHOLE):
        note = " (downhole sub only)" if i >= len(OBS_TABLE) else ""
        rows.append([str(i), f"`{f.name}`{note}", f.unit, f.meaning, f"{f.low:g}", f"{f.high:g}", f.stage])
    return _md_table(["row", "name", "unit", "meaning", "low", "high", "written by"], rows)


@generator("info_fields")
def info_fields() -> str:
    """Every ``info`` key (drill_env.envs.info.INFO_TABLE) with its type, unit, meaning, the stage that writes it
    and its NaN policy."""
    from drill_env.envs.info import INFO_TABLE

    rows = [[f"`{f.name}`", f.dtype, f.unit, f.meaning, f.stage, f.nan] for f in INFO_TABLE]
    return _md_table(["key", "type", "unit", "meaning", "written by", "NaN"], rows)


@generator("channels")
def channels() -> str:
    """The sensor channels of the env's true rows (drill_env.sensing.channels.CHANNEL_TABLE)."""
    from drill_env.sensing.channels import CHANNEL_TABLE, DOWNHOLE_CHANNEL_NAMES, SURFACE_CHANNEL_NAMES

    def kind(name: str) -> str:
        return (
            "surface"
            if name in SURFACE_CHANNEL_NAMES
            else "downhole"
            if name in DOWNHOLE_CHANNEL_NAMES
            else "truth"
        )

    rows = [
        [str(i), f"`{f.name}`", kind(f.name), f.unit, f.meaning, f.nan] for i, f in enumerate(CHANNEL_TABLE)
    ]
    return _md_table(["column", "channel", "kind", "unit", "meaning", "NaN"], rows)


@generator("table1_static")
def table1_static() -> str:
    """The paper's Table 1 string: the static elongation terms of eqs. 10–13 (``static_elongation()``)."""
    from drill_env.physics import static_elongation

    s = static_elongation()
    terms = ("tension", "drag", "ballooning", "thermal", "total")
    return _md_table(
        ["", *terms],
        [["ΔL_static, Table 1 [m]", *(f"{getattr(s, t):.3f}".replace("-", "−") for t in terms)]],
    )


@generator("kf_observability")
def kf_observability() -> str:
    """The paper's (A, C) at Δt = 0.01 s: rank and singular values of the observability matrix."""
    import numpy as np

    from drill_env.estimation.kalman import observability_matrix
    from drill_env.estimation.rop_kf import rop_model

    A, C, _, _ = rop_model(0.01)
    sv = np.linalg.svd(observability_matrix(A, C), compute_uv=False)
    return _md_table(
        ["observability matrix [C; CA; CA²; CA³]", "rank", "singular values"],
        [["the paper's A, C (Δt = 0.01 s)", str(int(np.linalg.matrix_rank(observability_matrix(A, C)))),
          ", ".join(f"{v:.4g}" for v in sv)]],
    )  # fmt: skip


@generator("d5_frequencies")
def d5_frequencies() -> str:
    """Closed-form natural frequencies of the §D.5 string (rod + tip mass) and the 30 m-element model's."""
    from drill_env.params.geometry import physics_d5_string
    from drill_env.physics.distributed_check import closed_form_frequencies, discrete_frequencies
    from drill_env.physics.distributed_params import build_distributed

    s = physics_d5_string()
    m = build_distributed(s)
    rows = []
    for kind in ("axial", "torsional"):
        cf, dm = closed_form_frequencies(s, kind), discrete_frequencies(m, kind)
        rows.append([kind, " / ".join(f"{f:.4f}" for f in cf[:3]), " / ".join(f"{f:.4f}" for f in dm[:3])])
    return _md_table(
        ["mode family", "closed form f1 / f2 / f3 [Hz]", f"model, {m.n_elements} elements [Hz]"], rows
    )
