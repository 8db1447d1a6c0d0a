"""``uav-coop train``: PPO or SAC on ``CoopVecEnv`` (parameter sharing), with held-out
evaluation, checkpoints, resume, TensorBoard logs and a progress bar.

Run folder ``out/``:

- ``config.json``: the ``TrainConfig`` (a resume must match it, ``timesteps`` aside);
- ``logs/``: SB3's TensorBoard events and ``progress.csv`` (one subfolder per (re)start);
- ``eval.csv``: every evaluation (timesteps, plant, ``training.evaluation.SUMMARY_KEYS``),
  rewritten atomically; ``learning_curve.png`` drawn from it;
- ``checkpoint.zip`` (+ ``replay_buffer.pkl`` for SAC) and ``checkpoint.json``: the resume
  point, written atomically every ``checkpoint_freq`` timesteps;
- ``best_model.zip`` + ``best.json``: the checkpoint with the best held-out evaluation so far
  (``select_plant``: success rate, then median spread);
- ``model.zip`` + ``model.json`` (config, the shipped checkpoint's timesteps and evaluation,
  wall time): the trained policy (the best checkpoint when ``select_best``), loadable by
  ``baselines.learned.LearnedPolicy``.

A resumed run continues from the checkpoint's weights, optimiser state and timestep count
with new episode streams (seeded from the seed and the timestep reached), so it is a faithful
continuation but not bit-identical to an uninterrupted run.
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

from training.config import TrainConfig
from training.evaluation import SUMMARY_KEYS, evaluate_policy_batched
from uav_coop_env.atomic_io import atomic_write, atomic_write_text

EVAL_COLUMNS = ("timesteps", "wall_s", "plant") + SUMMARY_KEYS


def _algo_class(algo: str) -> Any:
    from stable_baselines3 import PPO, SAC

    return {"ppo": PPO, "sac": SAC}[algo]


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


def _save_model_atomic(model: Any, path: Path) -> None:
    atomic_write(path, model.save)  # SB3 saves into an open binary file as well


def _write_eval_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=EVAL_COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_text(path, buf.getvalue())


def read_eval_csv(path: str | os.PathLike) -> list[dict[str, Any]]:
    """Rows of an ``eval.csv`` (numbers as floats, plant as str)."""
    with Path(path).open(newline="") as f:
        return [{k: (v if k == "plant" else float(v)) for k, v in r.items()}
                for r in csv.DictReader(f)]


def plot_learning_curve(rows: list[dict[str, Any]], path: str | os.PathLike,
                        title: str = "") -> None:
    """Success rate, median arrival spread, median heading error and mean return per agent
    against timesteps, one line per evaluation plant."""
    from uav_coop_env.plotting import pyplot, save_figure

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
                   started: float, progress: bool) -> Any:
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
                save_checkpoint(self.model, config, out)
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

    return Callback()


def run_evaluation(model: Any, config: TrainConfig, out: Path, rows: list[dict[str, Any]],
                   started: float) -> list[dict[str, Any]]:
    """Evaluate on every plant of ``config.eval_plants``, log, append to ``eval.csv``."""
    new = []
    for plant in config.eval_plants:
        summary = evaluate_policy_batched(model, config.env_kwargs(plant),
                                          config.eval_episodes, config.eval_seed)
        for key, value in summary.items():
            model.logger.record(f"eval_{plant}/{key}", value)
        new.append({"timesteps": model.num_timesteps, "wall_s": time.time() - started,
                    "plant": plant, **summary})
    rows.extend(new)
    _write_eval_csv(out / "eval.csv", rows)
    chosen = next(r for r in new if r["plant"] == config.select_plant)
    best_path = out / "best.json"
    best = json.loads(best_path.read_text()) if best_path.exists() else None
    if best is None or _score(chosen) > _score(best["summary"]):
        _save_model_atomic(model, out / "best_model.zip")
        atomic_write_text(best_path, json.dumps({"timesteps": int(model.num_timesteps),
                                                 "summary": chosen}, indent=2) + "\n")
    plot_learning_curve(rows, out / "learning_curve.png",
                        f"{config.algo.upper()} on {config.plant}, seed {config.seed}")
    return new


def _score(summary: dict[str, Any]) -> tuple[float, float]:
    """Checkpoint ranking: success rate, then lower median arrival spread."""
    return (float(summary["success_rate"]), -float(summary["spread_median_s"]))


def save_checkpoint(model: Any, config: TrainConfig, out: Path) -> None:
    """The resume point: weights + optimiser (+ replay buffer for SAC), atomically."""
    _save_model_atomic(model, out / "checkpoint.zip")
    if config.algo == "sac":
        atomic_write(out / "replay_buffer.pkl", model.save_replay_buffer)
    atomic_write_text(out / "checkpoint.json",
                      json.dumps({"num_timesteps": int(model.num_timesteps)}) + "\n")


def _check_resume(config: TrainConfig, out: Path) -> bool:
    """True when ``out`` holds a checkpoint of this same experiment."""
    path = out / "config.json"
    if not path.exists():
        return False
    saved = json.loads(path.read_text())
    mine = json.loads(json.dumps(config.to_dict()))
    diff = sorted(k for k in set(saved) | set(mine)
                  if k != "timesteps" and saved.get(k) != mine.get(k))
    if diff:
        raise ValueError(f"{out} holds a run with a different config (fields {diff}); "
                         f"use another --out or the same settings to resume")
    return (out / "checkpoint.zip").exists()


def train(config: TrainConfig, progress: bool = True) -> dict[str, Any]:
    """Train (or resume) one run; returns the final ``model.json`` content."""
    import torch
    from stable_baselines3.common.logger import configure

    from uav_coop_env.vector import CoopVecEnv

    torch.set_num_threads(config.torch_threads)
    out = Path(config.out)
    out.mkdir(parents=True, exist_ok=True)
    resume = _check_resume(config, out)
    atomic_write_text(out / "config.json", json.dumps(config.to_dict(), indent=2) + "\n")
    started = time.time()
    eval_rows = read_eval_csv(out / "eval.csv") if resume and (out / "eval.csv").exists() else []
    done = json.loads((out / "checkpoint.json").read_text())["num_timesteps"] if resume else 0
    env = CoopVecEnv(n_teams=config.n_envs, seed=config.seed + done, plan_pool=config.plan_pool,
                     **config.env_kwargs())
    if resume:
        model = _algo_class(config.algo).load(out / "checkpoint.zip", env=env, device="cpu")
        if config.algo == "sac" and (out / "replay_buffer.pkl").exists():
            model.load_replay_buffer(out / "replay_buffer.pkl")
    else:
        model = make_model(config, env)
    model.set_logger(configure(str(out / "logs" / f"from_{done}"), ["csv", "tensorboard"]))
    callback = _make_callback(config, out, eval_rows, started, progress)
    remaining = config.timesteps - model.num_timesteps
    t0 = time.perf_counter()
    if remaining > 0:
        model.learn(total_timesteps=remaining, callback=callback, reset_num_timesteps=False,
                    progress_bar=False)
    wall = time.perf_counter() - t0
    if not eval_rows or eval_rows[-1]["timesteps"] != model.num_timesteps:
        if config.eval_episodes:
            run_evaluation(model, config, out, eval_rows, started)
    save_checkpoint(model, config, out)
    shipped = model.num_timesteps
    if config.select_best and (out / "best_model.zip").exists():
        shipped = json.loads((out / "best.json").read_text())["timesteps"]
        best = (out / "best_model.zip").read_bytes()
        atomic_write(out / "model.zip", lambda f: f.write(best))
    else:
        _save_model_atomic(model, out / "model.zip")
    final = {r["plant"]: {k: r[k] for k in SUMMARY_KEYS}
             for r in eval_rows if r["timesteps"] == shipped}
    info = {"config": config.to_dict(), "num_timesteps": int(model.num_timesteps),
            "model_timesteps": int(shipped),
            "train_wall_s_this_run": wall,
            "timesteps_per_s_this_run": (max(remaining, 0) / wall) if wall > 0 else None,
            "padding_fraction": env.padding_fraction, "final_eval": final,
            "sb3_version": _sb3_version(), "torch_threads": config.torch_threads}
    atomic_write_text(out / "model.json", json.dumps(info, indent=2, default=_json_default)
                      + "\n")
    return info


def _sb3_version() -> str:
    import stable_baselines3

    return stable_baselines3.__version__


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")
