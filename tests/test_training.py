"""``uav-coop train``: a PPO smoke run writes a loadable model, seeds reproduce the first
update, runs resume, the SuperSuit route trains, and the shipped models load and act."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from baselines.learned import (  # noqa: E402
    INTERFACE_KEYS,
    MODELS_DIR,
    SHIPPED_MODELS,
    LearnedPolicy,
)
from training.config import TrainConfig  # noqa: E402
from uav_coop_cli.main import main  # noqa: E402
from uav_coop_env import uav_coop_v0  # noqa: E402

SMOKE = ["--timesteps", "4096", "--n-envs", "2", "--plan-pool", "8", "--eval-freq", "0",
         "--eval-episodes", "2"]


def first_update(run: Path) -> dict[str, float]:
    with (run / "logs" / "from_0" / "progress.csv").open() as f:
        row = next(r for r in csv.DictReader(f) if r["train/loss"])
    return {k: float(row[k]) for k in ("train/loss", "train/value_loss",
                                       "train/policy_gradient_loss", "train/approx_kl")}


def test_ppo_smoke_run_writes_a_loadable_model_and_seeds_reproduce(tmp_path, capsys):
    runs = [tmp_path / "a", tmp_path / "b", tmp_path / "c"]
    for run, seed in zip(runs, ("3", "3", "4"), strict=True):
        assert main(["train", "--algo", "ppo", "--seed", seed, "--out", str(run), *SMOKE]) == 0
    assert "model.safetensors" in capsys.readouterr().out
    info = json.loads((runs[0] / "model.json").read_text())
    assert info["num_timesteps"] == 4096 and info["config"]["action_mode"] == "residual"
    assert set(info["final_eval"]) == {"point_mass", "six_dof"}
    # The shipped model is the best evaluated checkpoint (here the only evaluation: the end).
    best = json.loads((runs[0] / "best.json").read_text())
    assert info["model_timesteps"] == best["timesteps"] == 4096
    assert info["final_eval"]["point_mass"]["success_rate"] == best["summary"]["success_rate"]
    assert (runs[0] / "learning_curve.png").stat().st_size > 0
    assert list((runs[0] / "logs" / "from_0").glob("events.out.tfevents.*"))
    # Same seed, same first-update losses; another seed differs.
    assert first_update(runs[0]) == first_update(runs[1])
    assert first_update(runs[0]) != first_update(runs[2])
    # The model flies the ParallelEnv through the harness's policy interface.
    policy = LearnedPolicy(f"ppo:{runs[0] / 'model'}")
    env = uav_coop_v0.parallel_env(scenario="random", plant="point_mass",
                                   action_mode=policy.action_mode)
    obs, _ = env.reset(seed=0)
    policy.reset(env, 0)
    for _ in range(5):
        actions = policy.act(obs, env)
        assert set(actions) == set(env.agents)
        assert all(a.shape == (2,) and np.all(np.abs(a) <= 1) for a in actions.values())
        obs, *_ = env.step(actions)


def test_training_resumes_from_its_checkpoint(tmp_path):
    run = tmp_path / "r"
    args = ["train", "--algo", "ppo", "--seed", "0", "--out", str(run), *SMOKE]
    assert main(args) == 0
    args[args.index("--timesteps") + 1] = "8192"
    assert main(args) == 0
    info = json.loads((run / "model.json").read_text())
    assert info["num_timesteps"] == 8192
    assert (run / "logs" / "from_4096").is_dir()
    with pytest.raises(SystemExit, match="different config"):
        main(["train", "--algo", "ppo", "--seed", "1", "--out", str(run), *SMOKE])


def test_absolute_action_mode_trains_too(tmp_path):
    run = tmp_path / "abs"
    assert main(["train", "--algo", "ppo", "--action-mode", "absolute", "--out", str(run),
                 *SMOKE]) == 0
    assert LearnedPolicy(f"ppo:{run / 'model.safetensors'}").action_mode == "absolute"


def test_sac_smoke_run_resumes_with_its_replay_buffer(tmp_path):
    from training.checkpoint import read_checkpoint

    run = tmp_path / "s"
    args = ["train", "--algo", "sac", "--out", str(run), "--timesteps", "1200",
            "--n-envs", "1", "--plan-pool", "4", "--eval-freq", "0",
            "--eval-episodes", "1", "--config", str(_json(tmp_path, {
                "learning_starts": 200, "batch_size": 64, "buffer_size": 5000,
                "eval_plants": ["point_mass"]}))]
    assert main(args) == 0
    state = read_checkpoint(run / "checkpoint.pt")
    reached = state["num_timesteps"]
    assert reached >= 1200 and state["replay_buffer"]["pos"] == reached // 4  # 4 sub-envs
    assert "log_ent_coef" in state["variables"]
    args[args.index("--timesteps") + 1] = "2000"
    assert main(args) == 0
    state = read_checkpoint(run / "checkpoint.pt")
    # The buffer carried on: every transition of both runs is in it.
    assert state["replay_buffer"]["pos"] == state["num_timesteps"] // 4
    assert state["history"] == [reached, state["num_timesteps"]]


def _json(tmp_path: Path, data: dict) -> Path:
    path = tmp_path / "cfg.json"
    path.write_text(json.dumps(data))
    return path


def test_train_config_rejects_bad_fields():
    with pytest.raises(ValueError, match="algo"):
        TrainConfig(algo="dqn")
    with pytest.raises(ValueError, match="n_envs"):
        TrainConfig(n_envs=0)
    with pytest.raises(ValueError, match="unknown TrainConfig field"):
        TrainConfig.from_dict({"lr": 1e-3})
    with pytest.raises(SystemExit, match="timesteps"):
        main(["train", "--timesteps", "0", "--out", "/nonexistent/never"])


def test_supersuit_route_trains_with_sb3():
    pytest.importorskip("supersuit")
    from stable_baselines3 import PPO

    from training.supersuit_route import make_supersuit_vec_env

    vec = make_supersuit_vec_env(2, scenario="random", plant="point_mass",
                                 action_mode="residual", max_cycles=20)
    assert vec.num_envs == 8
    model = PPO("MlpPolicy", vec, n_steps=32, batch_size=64, seed=1, device="cpu")
    model.learn(512)  # across several black-death episode ends
    assert model.num_timesteps >= 512


@pytest.mark.parametrize("name", sorted(SHIPPED_MODELS))
def test_shipped_models_load_and_fly_the_paper_scenario(name):
    """The committed models load, act inside the action space and bring the team home,
    whatever task they were trained on (only their interface keywords come with them)."""
    algo, file = SHIPPED_MODELS[name]
    model = MODELS_DIR / file
    assert model.exists() and model.with_suffix(".json").exists()
    for stem in ("_eval.csv", "_learning_curve.png"):
        assert (MODELS_DIR / (model.stem + stem)).exists()
    policy = LearnedPolicy(name)
    assert policy.algo == algo and policy.env_kwargs["action_mode"] == "residual"
    assert set(policy.env_kwargs) <= set(INTERFACE_KEYS)
    env = uav_coop_v0.parallel_env(scenario="paper", plant="point_mass", **policy.env_kwargs)
    obs, _ = env.reset(seed=0)
    policy.reset(env, 0)
    while env.agents:
        actions = policy.act(obs, env)
        assert set(actions) == set(env.agents)
        assert all(np.isfinite(a).all() and np.all(np.abs(a) <= 1) for a in actions.values())
        obs, *_ = env.step(actions)
    metrics = env.unwrapped.episode_metrics
    assert metrics["all_arrived"] and metrics["arrival_time_spread_s"] < 5.0


def test_a_model_refuses_an_env_with_another_interface():
    """``ppo-windy`` corrects the wind-aware follower; flown over the wind-blind one its
    actions would mean something else, so the env it is given must match."""
    policy = LearnedPolicy("ppo-windy")
    assert policy.env_kwargs["residual_nominal"] == "vector_field_wind"
    env = uav_coop_v0.parallel_env(task="crowded-n8", plant="point_mass",
                                   **{**policy.env_kwargs, "residual_nominal": "vector_field"})
    env.reset(seed=0)
    with pytest.raises(ValueError, match="residual_nominal"):
        policy.reset(env, 0)
