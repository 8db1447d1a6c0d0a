"""Layers point one way (docs/design.md, "Architecture"), checked in fresh interpreters.

    physics and geometry  <-  the environment package  <-  baselines  <-  training

The package never imports ``baselines`` or ``training``; importing it loads no RL library
at all (the Gymnasium ids are registered by ``uav_coop_env.envs.registration``, which every
environment face imports); plants, Dubins geometry, planning and disturbances load no
gymnasium and no pettingzoo.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.import_graph import import_graph

RL = ("gymnasium", "pettingzoo", "torch", "stable_baselines3", "supersuit")
ABOVE = ("baselines", "training")


def _loaded_after(statement: str) -> set[str]:
    """Top-level module names in ``sys.modules`` after running ``statement`` in a fresh
    interpreter."""
    code = f"import sys, json\n{statement}\nprint(json.dumps(sorted({{m.split('.')[0] for m in " \
           f"sys.modules}})))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    return set(json.loads(out.stdout.strip().splitlines()[-1]))


@pytest.mark.parametrize("module", ["uav_coop_env", "uav_coop_env.plants",
                                    "uav_coop_env.geometry.dubins",
                                    "uav_coop_env.geometry.dubins_path",
                                    "uav_coop_env.planning", "uav_coop_env.disturbances",
                                    "uav_coop_env.sim.metrics"])
def test_the_package_and_its_physics_load_no_rl_library(module):
    loaded = _loaded_after(f"import {module}")
    assert not loaded & set(RL + ABOVE), loaded & set(RL + ABOVE)


@pytest.mark.parametrize("statement", [
    "import uav_coop_env",
    "from uav_coop_env import uav_coop_v0; uav_coop_v0.parallel_env(plant='point_mass')",
])
def test_the_package_loads_no_learning_library_and_nothing_above_it(statement):
    loaded = _loaded_after(statement)
    assert not loaded & {"torch", "stable_baselines3", *ABOVE}, loaded & {
        "torch", "stable_baselines3", *ABOVE}


@pytest.mark.parametrize("statement", [
    "import gymnasium; gymnasium.make('uav_coop_env.envs.registration:UAVCoop-v0')",
    "import gymnasium; from uav_coop_env import uav_coop_v0; gymnasium.make('UAVCoop-v0')",
    "import gymnasium; import uav_coop_env.envs.vector; gymnasium.make('UAVCoop-v0')",
])
def test_every_face_makes_the_gymnasium_id_available(statement):
    assert "uav_coop_env" in _loaded_after(statement)


def test_the_gymnasium_id_is_not_there_before_any_face_is_imported():
    out = subprocess.run([sys.executable, "-c", "import gymnasium, uav_coop_env; "
                          "print('UAVCoop-v0' in gymnasium.registry)"],
                         capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_the_command_line_starts_without_a_learning_library():
    # ``uav-coop --help`` and the scripted evaluations must not pay for torch's import.
    loaded = _loaded_after("import uav_coop_cli.main")
    assert not loaded & {"torch", "stable_baselines3"}, loaded & {"torch", "stable_baselines3"}


def test_baselines_load_no_training():
    loaded = _loaded_after("import baselines.harness.monte_carlo, baselines.harness.plots")
    assert "training" not in loaded and "torch" not in loaded


ROOT = Path(__file__).resolve().parent.parent

#: Block of the environment package -> the blocks its modules may import (their own included).
#: ``root`` is the package's ``__init__`` (it imports nothing; ``uav_coop_v0`` loads lazily).
ENV_BLOCKS = {
    "root": {"root"},
    "common": {"common"},
    "geometry": {"common", "geometry"},
    "disturbances": {"common", "disturbances"},
    "planning": {"common", "geometry", "planning"},
    "plants": {"common", "disturbances", "plants"},
    "sim": {"common", "geometry", "disturbances", "planning", "plants", "sim"},
    "tasks": {"common", "sim", "tasks"},
    "envs": {"common", "geometry", "disturbances", "planning", "plants", "sim", "tasks",
             "envs"},
    "uav_coop_v0": {"envs", "uav_coop_v0"},
}
#: Package -> the packages it may import.
PACKAGE_FLOORS = {
    "uav_coop_env": {"uav_coop_env"},
    "baselines": {"uav_coop_env", "baselines"},
    "training": {"uav_coop_env", "baselines", "training"},
    "uav_coop_cli": {"uav_coop_env", "baselines", "training", "uav_coop_cli"},
}
#: Blocks that must name no RL library anywhere in their code.
NO_RL_BLOCKS = ("common", "geometry", "disturbances", "planning", "plants", "sim", "tasks")
RL_LIBRARIES = {*RL, "ray", "torchrl", "tensordict", "vmas", "benchmarl"}


def _block(module: str) -> str:
    """The block of an environment module: ``uav_coop_env.sim.core`` -> ``sim``."""
    parts = module.split(".")
    return "root" if len(parts) == 1 else parts[1].removesuffix(".py")


def layer_violations(root: Path) -> list[str]:
    """Every import, anywhere in the code under ``root``, that breaks a rule above."""
    graph = import_graph(root)
    found = []
    for module, deps in sorted(graph.internal.items()):
        package = module.split(".")[0]
        for dep in sorted(deps):
            where = f"{module} imports {dep} (line {graph.lines[module, dep]})"
            if dep.split(".")[0] not in PACKAGE_FLOORS[package]:
                found.append(f"{where}: {package} is below {dep.split('.')[0]}")
            elif package == "uav_coop_env" and dep.startswith("uav_coop_env"):
                if _block(dep) not in ENV_BLOCKS[_block(module)]:
                    found.append(f"{where}: {_block(module)} is below {_block(dep)}")
        if package == "uav_coop_env" and _block(module) in NO_RL_BLOCKS:
            for library in sorted(graph.external[module] & RL_LIBRARIES):
                found.append(f"{module} imports {library}: {_block(module)} names no RL library")
    return found


def test_every_import_keeps_to_the_layers():
    assert layer_violations(ROOT) == []


def test_every_block_of_the_package_is_a_known_one():
    blocks = {_block(m) for m in import_graph(ROOT).internal if m.startswith("uav_coop_env")}
    assert blocks == set(ENV_BLOCKS)


def test_no_import_cycle_anywhere():
    assert import_graph(ROOT).cycle() is None


def _planted_copy(tmp_path: Path, module_file: str, code: str) -> Path:
    """A copy of the packages' sources with ``code`` appended to ``module_file``."""
    for package in ("uav_coop_env", "baselines", "training", "uav_coop_cli"):
        for path in (ROOT / package).rglob("*.py"):
            copy = tmp_path / path.relative_to(ROOT)
            copy.parent.mkdir(parents=True, exist_ok=True)
            copy.write_text(path.read_text())
    target = tmp_path / module_file
    target.write_text(target.read_text() + "\n\n" + code + "\n")
    return tmp_path


@pytest.mark.parametrize("module_file, code, expected", [
    # an upward import hidden in a function
    ("uav_coop_env/geometry/dubins.py", "def _planted():\n    import baselines.registry",
     "uav_coop_env.geometry.dubins imports baselines.registry"),
    # a type-only import of the core from the geometry
    ("uav_coop_env/geometry/reference_table.py",
     "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
     "    from uav_coop_env.sim.core import CoopCore",
     "geometry is below sim"),
    # the simulation core naming an RL library inside a function
    ("uav_coop_env/sim/rewards.py", "def _planted():\n    import gymnasium",
     "uav_coop_env.sim.rewards imports gymnasium"),
    # the baselines reaching up into training, relatively
    ("baselines/registry.py", "def _planted():\n    from ..training import train",
     "baselines.registry imports training.train"),
])
def test_a_planted_import_that_breaks_a_rule_is_found(tmp_path, module_file, code, expected):
    found = layer_violations(_planted_copy(tmp_path, module_file, code))
    assert any(expected in line for line in found), found


def test_a_planted_function_level_cycle_is_found(tmp_path):
    # common.angles is imported by geometry.dubins' kernel; an import back closes a circle.
    root = _planted_copy(tmp_path, "uav_coop_env/common/angles.py",
                         "def _planted():\n    from uav_coop_env.geometry import dubins")
    cycle = import_graph(root).cycle()
    assert cycle is not None and "uav_coop_env.common.angles" in cycle


def test_the_longest_chain_of_imports_is_at_most_16_modules():
    # Every import counted. 21 when the tree was first split into blocks; the aim is 10
    # (docs/design.md, "Architecture"): a longer chain is a new floor nobody planned.
    chain = import_graph(ROOT).longest_chain()
    assert len(chain) <= 16, " -> ".join(chain)
