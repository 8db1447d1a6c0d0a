"""Learned policies ship as safetensors + JSON: the numpy actor gives SB3's own deterministic
actions, a shipped model flies without SB3, SB3 zips are loaded only when named as trusted,
and crafted or damaged files are refused naming the file without running anything."""

from __future__ import annotations

import json
import pickle
import zipfile
from pathlib import Path

import numpy as np
import pytest

from baselines.learned import MODELS_DIR, SHIPPED_MODELS, LearnedPolicy, resolve_model
from baselines.policy_file import ModelFileError, load_policy, save_policy


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_the_numpy_actor_equals_sb3_predict(tmp_path, algo):
    """The exported network, flown by numpy, gives SB3's deterministic actions on random
    observations across the whole observation box (float32 rounding aside)."""
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO, SAC

    from training.export import network_from_sb3
    from uav_coop_env.envs.vector import CoopVecEnv

    env = CoopVecEnv(n_teams=1, seed=0, plan_pool=2, plant="point_mass", scenario="random")
    model = {"ppo": PPO, "sac": SAC}[algo]("MlpPolicy", env, seed=4, device="cpu",
                                           policy_kwargs={"net_arch": [32, 16]})
    import torch

    last = model.policy.actor.mu if algo == "sac" else model.policy.action_net
    with torch.no_grad():  # move the weights off their initial values, one output to an edge
        for p in model.policy.parameters():
            p.add_(0.1 * torch.randn_like(p))
        last.bias[0] += 2.0
    path = save_policy(tmp_path / "m", network_from_sb3(model, 3), {"config": {}})
    network, _ = load_policy(path)
    rng = np.random.default_rng(1)
    low, high = env.observation_space.low, env.observation_space.high
    obs = rng.uniform(low, high, size=(4000, low.size)).astype(np.float32)
    expected, _ = model.predict(obs, deterministic=True)
    # float32 both ways, summed in different orders: differences scale with the layers'
    # pre-activations (up to ~25 here: observations reach 10), ~1e-6 of them. A wrong
    # activation, layer order or output mapping is off by 1e-2 or more.
    np.testing.assert_allclose(network.act(obs), expected, atol=1e-4)
    assert np.abs(expected[:, 0]).max() > 0.95  # the comparison reaches the clip / squash


def test_a_shipped_model_flies_without_sb3_or_torch(tmp_path):
    """In a fresh interpreter that cannot import SB3 or torch, a shipped model acts."""
    import subprocess
    import sys

    code = ("import sys; sys.modules['torch'] = None; sys.modules['stable_baselines3'] = None\n"
            "from baselines.learned import LearnedPolicy\n"
            "from uav_coop_env import uav_coop_v0\n"
            "p = LearnedPolicy('sac-windy')\n"
            "env = uav_coop_v0.parallel_env(task='windy', plant='point_mass', **p.env_kwargs)\n"
            "obs, _ = env.reset(seed=0); p.reset(env, 0); a = p.act(obs, env)\n"
            "print(len(a))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=Path(__file__).resolve().parent.parent)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "4"


@pytest.mark.parametrize("name", sorted(SHIPPED_MODELS))
def test_shipped_models_are_safe_files_with_a_network_entry(name):
    algo, path, trusted = resolve_model(name)
    assert path.suffix == ".safetensors" and not trusted
    assert not list(MODELS_DIR.glob("*.zip")) and not list(MODELS_DIR.glob("*.pkl"))
    network, meta = load_policy(path)
    assert network.output == {"ppo": "clip", "sac": "tanh"}[algo]
    assert meta["config"]["algo"] == algo


class _Payload:
    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (Path.touch, (self.marker,))


def _crafted_sb3_zip(path: Path, marker: Path) -> None:
    """A zip laid out like SB3's whose pickled entries would create ``marker``."""
    blob = pickle.dumps(_Payload(marker))
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("data", json.dumps({"policy_class": {":serialized:": blob.hex()}}))
        z.writestr("policy.pth", blob)


def test_an_sb3_zip_is_refused_unless_named_as_trusted(tmp_path):
    marker = tmp_path / "code_ran"
    evil = tmp_path / "evil.zip"
    _crafted_sb3_zip(evil, marker)
    with pytest.raises(ModelFileError, match="unpickles Python objects.*export-model"):
        LearnedPolicy(f"ppo:{evil}")
    assert not marker.exists()
    # The opt-in spelling resolves to the zip (the user has said they trust it).
    assert resolve_model(f"ppo-zip:{evil}") == ("ppo", evil, True)


def test_a_pickle_passed_off_as_safetensors_is_refused_unread(tmp_path):
    marker = tmp_path / "code_ran"
    fake = tmp_path / "m.safetensors"
    fake.write_bytes(pickle.dumps(_Payload(marker)))
    (tmp_path / "m.json").write_text(json.dumps(
        json.loads((MODELS_DIR / "ppo.json").read_text())))
    with pytest.raises(ModelFileError, match="m.safetensors is not a safetensors file"):
        LearnedPolicy(f"ppo:{fake}")
    assert not marker.exists()


def _copy_ppo(tmp_path: Path) -> tuple[Path, dict]:
    network, meta = load_policy(MODELS_DIR / "ppo.safetensors")
    return save_policy(tmp_path / "m", network, {k: v for k, v in meta.items()
                                                 if k != "network"}), meta


@pytest.mark.parametrize("edit, message", [
    (lambda m: m["network"].update(activations=["tanh", "sigmoid"]), "activations"),
    (lambda m: m["network"].update(activations=["tanh"]), "tensors must be"),
    (lambda m: m["network"].update(output="identity"), "'output'"),
    (lambda m: m["network"].update(format=99), "format 1"),
    (lambda m: m["network"].update(action_low=[1.0, 1.0]), "action bounds"),
    (lambda m: m["network"]["observation_fields"].pop(), "observation layout"),
])
def test_a_model_json_that_does_not_fit_its_weights_is_refused(tmp_path, edit, message):
    path, _ = _copy_ppo(tmp_path)
    meta = json.loads(path.with_suffix(".json").read_text())
    edit(meta)
    path.with_suffix(".json").write_text(json.dumps(meta))
    with pytest.raises(ModelFileError, match=message):
        load_policy(path)


def test_damaged_weights_and_missing_files_are_named(tmp_path):
    from safetensors.numpy import save

    path, _ = _copy_ppo(tmp_path)
    path.write_bytes(path.read_bytes()[:-100])
    with pytest.raises(ModelFileError, match="m.safetensors is not a safetensors file"):
        load_policy(path)
    network, _ = load_policy(MODELS_DIR / "ppo.safetensors")
    pairs = enumerate(zip(network.weights, network.biases, strict=True))
    bad = {f"layer{k}.{p}": a for k, (w, b) in pairs for p, a in (("weight", w), ("bias", b))}
    bad["layer0.weight"] = np.full_like(bad["layer0.weight"], np.nan)
    path.write_bytes(save(bad))
    with pytest.raises(ModelFileError, match="non-finite"):
        load_policy(path)
    path.with_suffix(".json").unlink()
    with pytest.raises(ModelFileError, match="m.json is missing"):
        load_policy(path)
    with pytest.raises(ModelFileError, match="no model file"):
        LearnedPolicy(f"sac:{tmp_path / 'nothing'}")


def test_a_policy_refuses_an_env_with_another_observation_layout():
    from uav_coop_env import uav_coop_v0

    policy = LearnedPolicy("ppo")
    env = uav_coop_v0.parallel_env(scenario="paper", plant="point_mass",
                                   **{**policy.env_kwargs, "n_neighbors": 2})
    env.reset(seed=0)
    with pytest.raises(ValueError, match="n_neighbors|observation layout"):
        policy.reset(env, 0)


def test_a_policy_with_its_own_features_extractor_is_not_exported_silently():
    """The exported network starts at the first Linear layer; whatever an extractor computes
    before it would be dropped, so export refuses it."""
    pytest.importorskip("stable_baselines3")
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

    from training.export import network_from_sb3
    from uav_coop_env.envs.vector import CoopVecEnv

    class Scaled(BaseFeaturesExtractor):
        def __init__(self, space):
            super().__init__(space, features_dim=space.shape[0])

        def forward(self, obs):
            return 2.0 * torch.flatten(obs, 1)

    env = CoopVecEnv(n_teams=1, seed=0, plan_pool=2, plant="point_mass", scenario="random")
    model = PPO("MlpPolicy", env, device="cpu",
                policy_kwargs={"features_extractor_class": Scaled})
    with pytest.raises(ValueError, match="Scaled features extractor"):
        network_from_sb3(model, 3)
