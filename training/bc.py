"""Behaviour cloning from a ``drill-env dataset`` Minari dataset: the offline-RL baseline.

``python -m training.bc --dataset DIR/drill_env/RopControl/rop_seeker-v0 --out DIR2`` fits a small MLP policy
(observation → action, PyTorch) to the dataset's (observation, action) pairs by mean-squared error, then evaluates
it with the evaluation harness (:func:`training.evaluate.run_episodes`: the native vector env, one episode per
held-out seed, seeds 100000… by default, disjoint from the dataset's 0…) next to the agent it cloned (the dataset's
``algorithm_name``, when that is a baseline), paired per seed.

The policy: observations standardised with the dataset's mean and standard deviation, two hidden layers of
``--hidden`` units (tanh), a tanh output (the env's [-1, 1] action box). Adam, minibatches, ``--epochs`` passes;
the last ``--val-fraction`` of the episodes (at least one, when there are two or more) is held out for a
validation loss. The baselines are stateful controllers (timers, hill-climbing directions, filters); the MLP sees
one observation, whose rows include the previous setpoints, so it can copy "hold, then step" but not the timing.

Writes ``DIR2/policy.pt`` (tensors only, loaded with ``torch.load(weights_only=True)``), ``DIR2/bc.json`` (the
architecture, normalisation, loss curves, dataset and evaluation) and ``DIR2/results.md``. :class:`BCAgent` has
SB3's ``predict`` so it runs wherever a baseline runs.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from drill_env.atomicio import atomic_path, write_text
from drill_env.cliargs import positive_int, seed

POLICY_FILE = "policy.pt"
META_FILE = "bc.json"


@contextlib.contextmanager
def _torch_threads(n: int = 1) -> Iterator[None]:
    """Run torch on ``n`` threads, then restore: this small MLP gains nothing from more, and on a loaded machine
    torch's thread pool made the same training 50x slower (35 s wall instead of 0.7 s on 2 busy cores)."""
    import torch

    old = torch.get_num_threads()
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(old)


def dataset_arrays(ds: Any, episodes: Sequence[int] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(observations, actions) of the dataset's steps: each action with the observation it was chosen on."""
    obs, act = [], []
    for ep in ds.iterate_episodes(episodes):
        obs.append(np.asarray(ep.observations[:-1], dtype=np.float32))
        act.append(np.asarray(ep.actions, dtype=np.float32))
    return np.concatenate(obs), np.concatenate(act)


def build_mlp(n_obs: int, n_act: int, hidden: Sequence[int]) -> Any:
    import torch

    layers: list[Any] = []
    width = n_obs
    for h in hidden:
        layers += [torch.nn.Linear(width, int(h)), torch.nn.Tanh()]
        width = int(h)
    layers += [torch.nn.Linear(width, n_act), torch.nn.Tanh()]
    return torch.nn.Sequential(*layers)


class BCAgent:
    """A cloned policy behind SB3's ``predict`` (deterministic; no internal state)."""

    uses_observation = True

    def __init__(self, net: Any, obs_mean: np.ndarray, obs_std: np.ndarray, label: str = "bc") -> None:
        self.net = net.eval()
        self.obs_mean = np.asarray(obs_mean, dtype=np.float32)
        self.obs_std = np.asarray(obs_std, dtype=np.float32)
        self.label = label

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> tuple[np.ndarray, Any]:
        import torch

        o = np.asarray(observation, dtype=np.float32)
        single = o.ndim == 1
        x = (o.reshape(-1, o.shape[-1]) - self.obs_mean) / self.obs_std
        with torch.no_grad(), _torch_threads():
            a = self.net(torch.as_tensor(x)).numpy()
        return (a[0] if single else a), state

    @classmethod
    def load(cls, folder: str | Path, label: str | None = None) -> BCAgent:
        import torch

        folder = Path(folder)
        meta = json.loads((folder / META_FILE).read_text())
        tensors = torch.load(folder / POLICY_FILE, weights_only=True)
        net = build_mlp(meta["n_obs"], meta["n_act"], meta["hidden"])
        net.load_state_dict(tensors["state_dict"])
        return cls(net, tensors["obs_mean"].numpy(), tensors["obs_std"].numpy(), label or meta["label"])


def train_bc(
    obs: np.ndarray,
    act: np.ndarray,
    val: tuple[np.ndarray, np.ndarray] | None = None,
    hidden: Sequence[int] = (256, 256),
    epochs: int = 30,
    lr: float = 1e-3,
    batch_size: int = 512,
    seed: int = 0,
) -> tuple[BCAgent, dict[str, list[float]]]:
    """Fit the MLP to (obs, act) by MSE; returns the agent and the per-epoch losses (``train``, ``val``; the
    ``train`` list starts with the loss before the first update)."""
    with _torch_threads():
        return _train_bc(obs, act, val, hidden, epochs, lr, batch_size, seed)


def _train_bc(
    obs: np.ndarray,
    act: np.ndarray,
    val: tuple[np.ndarray, np.ndarray] | None,
    hidden: Sequence[int],
    epochs: int,
    lr: float,
    batch_size: int,
    seed: int,
) -> tuple[BCAgent, dict[str, list[float]]]:
    import torch

    if epochs < 1 or batch_size < 1 or not lr > 0:
        raise ValueError(f"epochs and batch_size must be >= 1 and lr > 0, got {epochs}, {batch_size}, {lr}")
    if len(obs) != len(act) or len(obs) == 0:
        raise ValueError(f"need as many observations as actions (> 0), got {len(obs)} and {len(act)}")
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    mean = obs.mean(axis=0)
    std = np.maximum(obs.std(axis=0), 1e-6)
    net = build_mlp(obs.shape[1], act.shape[1], hidden)
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    x = torch.as_tensor((obs - mean) / std, dtype=torch.float32)
    y = torch.as_tensor(act, dtype=torch.float32)
    vx = vy = None
    if val is not None and len(val[0]):
        vx = torch.as_tensor((val[0] - mean) / std, dtype=torch.float32)
        vy = torch.as_tensor(val[1], dtype=torch.float32)

    def full_loss(xx: Any, yy: Any) -> float:
        with torch.no_grad():
            return float(torch.mean((net(xx) - yy) ** 2))

    hist: dict[str, list[float]] = {
        "train": [full_loss(x, y)],
        "val": [] if vx is None else [full_loss(vx, vy)],
    }
    n = len(x)
    for _ in range(int(epochs)):
        net.train()
        for idx in np.array_split(rng.permutation(n), max(1, math.ceil(n / batch_size))):
            ii = torch.as_tensor(idx)
            loss = torch.mean((net(x[ii]) - y[ii]) ** 2)
            opt.zero_grad()
            loss.backward()
            opt.step()
        net.eval()
        hist["train"].append(full_loss(x, y))
        if vx is not None:
            hist["val"].append(full_loss(vx, vy))
    return BCAgent(net, mean, std), hist


def save(agent: BCAgent, out: Path, meta: dict[str, Any]) -> None:
    import torch

    sd = {k: v.detach().clone() for k, v in agent.net.state_dict().items()}
    payload = {
        "state_dict": sd,
        "obs_mean": torch.as_tensor(agent.obs_mean),
        "obs_std": torch.as_tensor(agent.obs_std),
    }
    with atomic_path(out / POLICY_FILE) as tmp:
        torch.save(payload, tmp)
    write_text(out / META_FILE, json.dumps(meta, indent=2, default=float) + "\n")


def _summary(x: np.ndarray) -> dict[str, float]:
    from training.evaluate import t_interval

    m, h = t_interval(x)
    return {"mean": m, "ci95": h}


def evaluate_clone(
    agent: BCAgent, teacher: str | None, env_id: str, env_kwargs: dict[str, Any], n_seeds: int, seed_base: int
) -> dict[str, Any]:
    """BC and its teacher on the same held-out seeds (paired): true ROP, return, and the differences."""
    import agents
    from training.evaluate import run_episodes

    seeds = list(range(seed_base, seed_base + n_seeds))
    rows: dict[str, Any] = {}
    runs = {"bc": run_episodes(agent, env_id, seeds, env_kwargs=env_kwargs, record=False)}
    if teacher in agents.BASELINES:
        cfg_agent = agents.make_baseline(teacher)
        runs[teacher] = run_episodes(cfg_agent, env_id, seeds, env_kwargs=env_kwargs, record=False)
    for name, res in runs.items():
        rows[name] = {k: _summary(res.per_episode[k]) for k in ("rop_true_m_per_h", "return", "episode_s")}
    if len(runs) == 2:
        bc, te = runs["bc"].per_episode, runs[str(teacher)].per_episode
        rows["bc_minus_teacher"] = {k: _summary(bc[k] - te[k]) for k in ("rop_true_m_per_h", "return")}
    return {"seeds": [seeds[0], seeds[-1]], "n": n_seeds, "agents": rows}


def run(
    dataset: str | Path,
    out: str | Path,
    hidden: Sequence[int] = (256, 256),
    epochs: int = 30,
    lr: float = 1e-3,
    batch_size: int = 512,
    seed: int = 0,
    val_fraction: float = 0.2,
    eval_seeds: int = 16,
    eval_seed_base: int = 100_000,
) -> dict[str, Any]:
    """Load, clone, save, evaluate (module docstring); returns what ``bc.json`` holds."""
    from drill_env.cli import make_output_dir
    from training.dataset import open_dataset

    if not 0.0 <= val_fraction < 1.0:
        raise ValueError(f"val_fraction must be in [0, 1), got {val_fraction}")
    if eval_seeds < 0:
        raise ValueError(f"eval_seeds must be >= 0, got {eval_seeds}")
    outp = make_output_dir(out)
    ds = open_dataset(dataset)
    n_ep = ds.total_episodes
    n_val = min(n_ep - 1, max(1, round(val_fraction * n_ep))) if (val_fraction > 0 and n_ep >= 2) else 0
    eps = list(ds.episode_indices)
    obs, act = dataset_arrays(ds, eps[: n_ep - n_val])
    val = dataset_arrays(ds, eps[n_ep - n_val :]) if n_val else None
    teacher = ds.storage.metadata.get("algorithm_name")
    t0 = time.process_time()
    agent, hist = train_bc(obs, act, val, hidden, epochs, lr, batch_size, seed)
    train_s = time.process_time() - t0
    agent.label = f"bc({teacher})" if teacher else "bc"
    spec = ds.env_spec
    env_kwargs = dict(spec.kwargs or {})
    if spec.max_episode_steps is not None:
        env_kwargs["max_episode_steps"] = spec.max_episode_steps
    meta: dict[str, Any] = {
        "label": agent.label,
        "dataset": str(dataset),
        "dataset_id": ds.id,
        "teacher": teacher,
        "env_id": spec.id,
        "env_kwargs": env_kwargs,
        "episodes": {"train": n_ep - n_val, "val": n_val},
        "samples": {"train": len(obs), "val": 0 if val is None else len(val[0])},
        "n_obs": int(obs.shape[1]),
        "n_act": int(act.shape[1]),
        "hidden": [int(h) for h in hidden],
        "epochs": epochs,
        "lr": lr,
        "batch_size": batch_size,
        "seed": seed,
        "train_cpu_s": train_s,
        "loss": hist,
    }
    save(agent, outp, meta)
    if eval_seeds:
        meta["evaluation"] = evaluate_clone(agent, teacher, spec.id, env_kwargs, eval_seeds, eval_seed_base)
    write_text(outp / META_FILE, json.dumps(meta, indent=2, default=float) + "\n")
    write_text(outp / "results.md", results_markdown(meta))
    return meta


def results_markdown(meta: dict[str, Any]) -> str:
    loss = meta["loss"]
    lines = [
        f"# Behaviour cloning of `{meta['teacher']}` ({meta['dataset_id']})",
        "",
        f"{meta['episodes']['train']} training episodes ({meta['samples']['train']} steps), "
        f"{meta['episodes']['val']} validation; MLP {meta['hidden']}, {meta['epochs']} epochs, "
        f"{meta['train_cpu_s']:.0f} s CPU.",
        f"MSE loss: train {loss['train'][0]:.4f} → {loss['train'][-1]:.4f}"
        + (f", validation {loss['val'][0]:.4f} → {loss['val'][-1]:.4f}" if loss["val"] else ""),
        "",
    ]
    ev = meta.get("evaluation")
    if ev:
        lines += [
            f"Evaluation on {ev['n']} held-out seeds {ev['seeds'][0]}…{ev['seeds'][1]} (mean ± 95 % t-interval; "
            "true ROP = metres drilled / scenario duration):",
            "",
            "| agent | true ROP [m/h] | return | episode [s] |",
            "|---|---|---|---|",
        ]
        for name, r in ev["agents"].items():
            cells = [f"{r[k]['mean']:.1f} ± {r[k]['ci95']:.1f}" if k in r else "" for k in
                     ("rop_true_m_per_h", "return", "episode_s")]  # fmt: skip
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def add_arguments(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.add_argument("--dataset", required=True, help="dataset folder (…/rop_seeker-v0) or Minari dataset id")
    p.add_argument("--out", required=True, help="output folder (policy.pt, bc.json, results.md)")
    p.add_argument("--hidden", type=int, nargs="+", default=[256, 256], help="hidden layer widths")
    p.add_argument("--epochs", type=positive_int, default=30)
    p.add_argument("--lr", type=float, default=1e-3)
    p.add_argument("--batch-size", type=positive_int, default=512)
    p.add_argument("--seed", type=seed, default=0)
    p.add_argument("--val-fraction", type=float, default=0.2, help="episodes held out for a validation loss")
    p.add_argument("--eval-seeds", type=int, default=16, help="held-out evaluation episodes (0: none)")
    p.add_argument("--eval-seed-base", type=int, default=100_000)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    p = add_arguments(
        argparse.ArgumentParser(prog="python -m training.bc", description=__doc__.split("\n\n")[0])
    )
    a = p.parse_args(argv)
    meta = run(a.dataset, a.out, a.hidden, a.epochs, a.lr, a.batch_size, a.seed, a.val_fraction, a.eval_seeds,
               a.eval_seed_base)  # fmt: skip
    print(results_markdown(meta), end="")
    print(f"written to {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
