"""``uav-coop train``: PPO or SAC on ``CoopVecEnv`` (parameter sharing), with held-out
evaluation, checkpoints, resume, TensorBoard logs and a progress bar.

Run folder ``out/``:

- ``config.json``: the ``TrainConfig`` (a resume must match it, ``timesteps`` aside);
- ``logs/``: SB3's TensorBoard events and ``progress.csv`` (one subfolder per (re)start);
- ``eval.csv``: every evaluation (timesteps, plant, ``training.held_out.SUMMARY_KEYS``),
  rewritten atomically; ``learning_curve.png`` drawn from it;
- ``evaluations/T.safetensors`` (+ ``.json``): the policy as evaluated at timestep ``T``;
- ``checkpoint.pt``: the resume point (``training.checkpoint``: weights, optimisers, counters,
  SAC's replay buffer, as plain data), written atomically every ``checkpoint_freq``
  timesteps; ``checkpoint.json`` repeats its timestep and history for people to read;
- ``best_model.safetensors`` + ``best_model.json`` and ``best.json``: the evaluated policy with
  the best held-out result so far (``select_plant``: success rate, then median spread);
- ``model.safetensors`` + ``model.json`` (config, network, the shipped policy's timesteps and
  evaluation, wall time): the trained policy (the best evaluated one when ``select_best``),
  loadable as ``ppo:out/model`` by ``baselines.learned.LearnedPolicy``.

Crash safety: every file is written atomically. A run killed at any moment (SIGKILL included)
and started again with the same command resumes from ``checkpoint.pt``; evaluations made after
that checkpoint are dropped with their snapshots and made again, so ``eval.csv`` and the
checkpoint history continue without gaps or duplicates. A resumed run continues from the
checkpoint's weights, optimiser state and timestep count with new episode streams (seeded
from the seed and the timestep reached): a faithful continuation, not bit-identical to an
uninterrupted run. A config, checkpoint or results file that is cut or corrupt is refused with
an error naming it, before anything in the folder is written.
"""

from __future__ import annotations

import csv
import io
import json
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from baselines.policy_file import load_policy, save_policy
from baselines.results_io import atomic_write_text
from training.checkpoint import read_checkpoint, restore, save_checkpoint
from training.config import TrainConfig
from training.export import network_from_sb3
from training.held_out import SUMMARY_KEYS, evaluate_policy_batched

EVAL_COLUMNS = ("timesteps", "wall_s", "plant") + SUMMARY_KEYS
#: Folder of the per-evaluation policy snapshots inside a run folder.
SNAPSHOTS = "evaluations"


def learning_rate(config: TrainConfig) -> Any:
    """The Adam step size: a constant or SB3's schedule of the remaining progress (1 -> 0)."""
    if config.lr_schedule == "constant":
        return config.learning_rate
    start = config.learning_rate
    return lambda remaining: start * remaining


def make_model(config: TrainConfig, env: Any) -> Any:
    """A fresh SB3 model for ``config`` on ``env`` (CPU)."""
    arch = list(config.net_arch)
    lr = learning_rate(config)
    if config.algo == "ppo":
        from stable_baselines3 import PPO

        return PPO("MlpPolicy", env, learning_rate=lr, n_steps=config.n_steps,
                   batch_size=config.batch_size, n_epochs=config.n_epochs, gamma=config.gamma,
                   gae_lambda=config.gae_lambda, clip_range=config.clip_range,
                   ent_coef=config.ent_coef, seed=config.seed, device="cpu",
                   policy_kwargs={"net_arch": {"pi": arch, "vf": arch},
                                  "log_std_init": config.log_std_init})
    from stable_baselines3 import SAC

    return SAC("MlpPolicy", env, learning_rate=lr,
               buffer_size=config.buffer_size, batch_size=config.batch_size,
               learning_starts=config.learning_starts, gamma=config.gamma, tau=config.tau,
               train_freq=1, gradient_steps=config.gradient_steps, seed=config.seed,
               device="cpu", policy_kwargs={"net_arch": {"pi": arch, "qf": arch},
                                            "log_std_init": config.log_std_init})


def _write_eval_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=EVAL_COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_text(path, buf.getvalue())


def read_eval_csv(path: str | os.PathLike) -> list[dict[str, Any]]:
    """Rows of an ``eval.csv`` (numbers as floats, plant as str).

    Raises:
        ValueError: the file is cut, edited or not one this trainer wrote (names the line).
    """
    path = Path(path)
    try:
        with path.open(newline="") as f:
            reader = csv.DictReader(f)
            if tuple(reader.fieldnames or ()) != EVAL_COLUMNS:
                raise ValueError(f"{path} is not an eval.csv of this trainer (columns "
                                 f"{reader.fieldnames}); move it away to start the run over")
            rows = []
            for line, r in enumerate(reader, start=2):
                if None in r or any(v is None for v in r.values()):
                    raise ValueError(f"{path} line {line} is cut or has extra fields")
                try:
                    rows.append({k: (v if k == "plant" else float(v)) for k, v in r.items()})
                except ValueError:
                    raise ValueError(f"{path} line {line} holds a non-number: "
                                     f"{list(r.values())!r:.200}") from None
    except UnicodeDecodeError:
        raise ValueError(f"{path} is not text (not an eval.csv of this trainer)") from None
    return rows


def plot_learning_curve(rows: list[dict[str, Any]], path: str | os.PathLike,
                        title: str = "") -> None:
    """Success rate, median arrival spread, median heading error and mean return per agent
    against timesteps, one line per evaluation plant."""
    from baselines.harness.plots import pyplot, save_figure

    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    panels = (("success_rate", "success rate", None), ("spread_median_s", "median spread (s)",
              5.0), ("heading_median_deg", "median heading error (deg)", 5.0),
              ("mean_return", "mean return per agent", None))
    for ax, (key, label, limit) in zip(axes.flat, panels, strict=True):
        for plant in sorted({r["plant"] for r in rows}):
            pts = [(r["timesteps"], r[key]) for r in rows if r["plant"] == plant]
            ax.plot(*zip(*pts, strict=True), marker="o", ms=3, label=plant)
        if limit is not None:
            ax.axhline(limit, color="k", ls=":", lw=1, label="mission bound")
            ax.set_yscale("log")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("timesteps (agent-steps)")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(title)
    save_figure(fig, path)


def _make_callback(config: TrainConfig, out: Path, eval_rows: list[dict[str, Any]],
                   history: list[int], started: float, progress: bool) -> Any:
    """One SB3 callback: progress bar, periodic held-out evaluation and checkpoints (SB3 is
    imported here, so this module imports without it)."""
    from stable_baselines3.common.callbacks import BaseCallback
    from tqdm.auto import tqdm

    class Callback(BaseCallback):
        def _on_training_start(self) -> None:
            self.bar = tqdm(total=config.timesteps, initial=self.model.num_timesteps,
                            unit="step", unit_scale=True, desc=f"train {config.algo}",
                            disable=not progress)
            self.last = self.model.num_timesteps
            self.next_eval = (self._next(config.eval_freq) if config.eval_freq
                              else float("inf"))
            self.next_ckpt = self._next(config.checkpoint_freq)

        def _next(self, every: int) -> int:
            return (self.model.num_timesteps // every + 1) * every

        def _on_step(self) -> bool:
            t = self.model.num_timesteps
            self.bar.update(t - self.last)
            self.last = t
            if t >= self.next_eval:
                self.next_eval = self._next(config.eval_freq)
                run_evaluation(self.model, config, out, eval_rows, started)
                self.model.logger.record("rollout/padding_fraction",
                                         self.training_env.padding_fraction)  # type: ignore[attr-defined]
            if t >= self.next_ckpt:
                self.next_ckpt = self._next(config.checkpoint_freq)
                _checkpoint(self.model, out, history)
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

    return Callback()


def _snapshot(out: Path, timesteps: int) -> Path:
    return out / SNAPSHOTS / f"{timesteps}.safetensors"


def _policy_metadata(config: TrainConfig, timesteps: int, **extra: Any) -> dict[str, Any]:
    return {"config": config.to_dict(), "model_timesteps": int(timesteps), **extra}


def run_evaluation(model: Any, config: TrainConfig, out: Path, rows: list[dict[str, Any]],
                   started: float) -> list[dict[str, Any]]:
    """Evaluate on every plant of ``config.eval_plants``, log, keep the evaluated policy's
    snapshot, append to ``eval.csv`` and update the best policy."""
    new = []
    for plant in config.eval_plants:
        summary = evaluate_policy_batched(model, config.env_kwargs(plant),
                                          config.eval_episodes, config.eval_seed)
        for key, value in summary.items():
            model.logger.record(f"eval_{plant}/{key}", value)
        new.append({"timesteps": model.num_timesteps, "wall_s": time.time() - started,
                    "plant": plant, **summary})
    t = int(model.num_timesteps)
    save_policy(_snapshot(out, t), network_from_sb3(model, _n_neighbors(config)),
                _policy_metadata(config, t, eval={r["plant"]: r for r in new}))
    rows.extend(new)
    _write_eval_csv(out / "eval.csv", rows)
    _write_best(config, out, rows)
    plot_learning_curve(rows, out / "learning_curve.png",
                        f"{config.algo.upper()} on {config.plant}, seed {config.seed}")
    return new


def _n_neighbors(config: TrainConfig) -> int:
    from uav_coop_env.tasks import make_config

    return int(make_config(**config.env_kwargs()).n_neighbors)


def _write_best(config: TrainConfig, out: Path, rows: list[dict[str, Any]]) -> int | None:
    """Point ``best_model`` and ``best.json`` at the best evaluation in ``rows`` (ties: the
    earliest); returns its timesteps (None without evaluations)."""
    chosen = [r for r in rows if r["plant"] == config.select_plant]
    if not chosen:
        return None
    best = max(chosen, key=lambda r: (_score(r), -r["timesteps"]))
    t = int(best["timesteps"])
    network, meta = load_policy(_snapshot(out, t))
    save_policy(out / "best_model.safetensors", network, {k: v for k, v in meta.items()
                                                          if k != "network"})
    atomic_write_text(out / "best.json", json.dumps({"timesteps": t, "summary": best},
                                                    indent=2) + "\n")
    return t


def _score(summary: dict[str, Any]) -> tuple[float, float]:
    """Checkpoint ranking: success rate, then lower median arrival spread."""
    return (float(summary["success_rate"]), -float(summary["spread_median_s"]))


def _checkpoint(model: Any, out: Path, history: list[int]) -> None:
    """Write the resume point, then its human-readable summary."""
    save_checkpoint(model, out / "checkpoint.pt", history)
    history.append(int(model.num_timesteps))
    atomic_write_text(out / "checkpoint.json", json.dumps(
        {"num_timesteps": int(model.num_timesteps), "history": history}) + "\n")


def _read_config_json(path: Path) -> dict[str, Any]:
    try:
        saved = json.loads(path.read_text())
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path} is not valid JSON ({exc}); it is cut or was edited. Move "
                         f"it away (or fix it) to resume") from None
    if not isinstance(saved, dict):
        raise ValueError(f"{path} must hold a JSON object (a TrainConfig)")
    return saved


def _read_resume(config: TrainConfig, out: Path) -> tuple[dict[str, Any] | None,
                                                          list[dict[str, Any]]]:
    """Read and check everything a resume needs before anything in ``out`` is written:
    (checkpoint state or None for a fresh start, evaluation rows up to the checkpoint).

    Raises:
        ValueError: ``out`` holds another experiment, or a cut or corrupt file (named).
    """
    path = out / "config.json"
    if not path.exists():
        return None, []
    saved = _read_config_json(path)
    mine = json.loads(json.dumps(config.to_dict()))
    diff = sorted(k for k in set(saved) | set(mine)
                  if k != "timesteps" and saved.get(k) != mine.get(k))
    if diff:
        raise ValueError(f"{out} holds a run with a different config (fields {diff}); "
                         f"use another --out or the same settings to resume")
    if (out / "checkpoint.zip").exists() and not (out / "checkpoint.pt").exists():
        raise ValueError(f"{out} holds a checkpoint.zip of an earlier version of this trainer "
                         f"(SB3's format, which unpickles code); it cannot be resumed. Use "
                         f"another --out")
    state = read_checkpoint(out / "checkpoint.pt") if (out / "checkpoint.pt").exists() \
        else None
    rows = read_eval_csv(out / "eval.csv") if (out / "eval.csv").exists() else []
    reached = state["num_timesteps"] if state is not None else 0
    return state, [r for r in rows if r["timesteps"] <= reached]


def _drop_later_evaluations(config: TrainConfig, out: Path, rows: list[dict[str, Any]],
                            reached: int) -> None:
    """Evaluations after the checkpoint are made again: their rows (already left out of
    ``rows``) and snapshots go, and the best policy is chosen again among those kept."""
    for snap in (out / SNAPSHOTS).glob("*.safetensors"):
        if snap.stem.isdigit() and int(snap.stem) > reached:
            snap.unlink()
            snap.with_suffix(".json").unlink(missing_ok=True)
    if (out / "eval.csv").exists():
        _write_eval_csv(out / "eval.csv", rows)
    if _write_best(config, out, rows) is None:
        for name in ("best_model.safetensors", "best_model.json", "best.json"):
            (out / name).unlink(missing_ok=True)


def train(config: TrainConfig, progress: bool = True) -> dict[str, Any]:
    """Train (or resume) one run; returns the final ``model.json`` content."""
    import torch
    from stable_baselines3.common.logger import configure

    from uav_coop_env.envs.vector import CoopVecEnv

    torch.set_num_threads(config.torch_threads)
    out = Path(config.out)
    out.mkdir(parents=True, exist_ok=True)
    state, eval_rows = _read_resume(config, out)
    done = int(state["num_timesteps"]) if state is not None else 0
    history = [int(t) for t in state["history"]] if state is not None else []
    atomic_write_text(out / "config.json", json.dumps(config.to_dict(), indent=2) + "\n")
    _drop_later_evaluations(config, out, eval_rows, done)
    started = time.time()
    env = CoopVecEnv(n_teams=config.n_envs, seed=config.seed + done, plan_pool=config.plan_pool,
                     **config.env_kwargs())
    model = make_model(config, env)
    if state is not None:
        restore(model, state, out / "checkpoint.pt")
    model.set_logger(configure(str(out / "logs" / f"from_{done}"), ["csv", "tensorboard"]))
    callback = _make_callback(config, out, eval_rows, history, started, progress)
    remaining = config.timesteps - model.num_timesteps
    t0 = time.perf_counter()
    if remaining > 0:
        model.learn(total_timesteps=remaining, callback=callback, reset_num_timesteps=False,
                    progress_bar=False)
    wall = time.perf_counter() - t0
    if not eval_rows or eval_rows[-1]["timesteps"] != model.num_timesteps:
        if config.eval_episodes:
            run_evaluation(model, config, out, eval_rows, started)
    if not history or history[-1] != model.num_timesteps:
        _checkpoint(model, out, history)
    best = _read_best(out) if config.select_best else None
    shipped = best if best is not None else int(model.num_timesteps)
    final = {r["plant"]: {k: r[k] for k in SUMMARY_KEYS}
             for r in eval_rows if r["timesteps"] == shipped}
    info = {"config": config.to_dict(), "num_timesteps": int(model.num_timesteps),
            "model_timesteps": int(shipped),
            "train_wall_s_this_run": wall,
            "timesteps_per_s_this_run": (max(remaining, 0) / wall) if wall > 0 else None,
            "padding_fraction": env.padding_fraction, "final_eval": final,
            "sb3_version": _sb3_version(), "torch_threads": config.torch_threads}
    info = json.loads(json.dumps(info, default=_json_default))
    network = load_policy(_snapshot(out, shipped))[0] if _snapshot(out, shipped).exists() \
        else network_from_sb3(model, _n_neighbors(config))
    save_policy(out / "model.safetensors", network, info)
    return info


def _read_best(out: Path) -> int | None:
    path = out / "best.json"
    return int(json.loads(path.read_text())["timesteps"]) if path.exists() else None


def _sb3_version() -> str:
    import stable_baselines3

    return stable_baselines3.__version__


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")
