"""Layers point one way (docs/design.md, "Architecture"), checked in fresh interpreters.

    physics and geometry  <-  the environment package  <-  baselines  <-  training

The package never imports ``baselines`` or ``training``; importing it loads no RL library
at all (the Gymnasium ids are registered by ``uav_coop_env.registration``, which every
environment face imports); plants, Dubins geometry, planning and disturbances load no
gymnasium and no pettingzoo.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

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


@pytest.mark.parametrize("module", ["uav_coop_env", "uav_coop_env.plants", "uav_coop_env.dubins",
                                    "uav_coop_env.dubins_path",
                                    "uav_coop_env.planning", "uav_coop_env.disturbances",
                                    "uav_coop_env.metrics"])
def test_the_package_and_its_physics_load_no_rl_library(module):
    loaded = _loaded_after(f"import {module}")
    assert not loaded & set(RL + ABOVE), loaded & set(RL + ABOVE)


@pytest.mark.parametrize("statement", [
    "import uav_coop_env",
    "from uav_coop_env import uav_coop_v0; uav_coop_v0.parallel_env(plant='point_mass')",
    "import uav_coop_env.cli",
])
def test_the_package_loads_no_learning_library_and_nothing_above_it(statement):
    loaded = _loaded_after(statement)
    assert not loaded & {"torch", "stable_baselines3", *ABOVE}, loaded & {
        "torch", "stable_baselines3", *ABOVE}


@pytest.mark.parametrize("statement", [
    "import gymnasium; gymnasium.make('uav_coop_env.registration:UAVCoop-v0')",
    "import gymnasium; from uav_coop_env import uav_coop_v0; gymnasium.make('UAVCoop-v0')",
    "import gymnasium; import uav_coop_env.vector; gymnasium.make('UAVCoop-v0')",
])
def test_every_face_makes_the_gymnasium_id_available(statement):
    assert "uav_coop_env" in _loaded_after(statement)


def test_the_gymnasium_id_is_not_there_before_any_face_is_imported():
    out = subprocess.run([sys.executable, "-c", "import gymnasium, uav_coop_env; "
                          "print('UAVCoop-v0' in gymnasium.registry)"],
                         capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_baselines_load_no_training():
    loaded = _loaded_after("import baselines.evaluate, baselines.plots")
    assert "training" not in loaded and "torch" not in loaded


def _module_level_imports() -> dict[str, set[str]]:
    """Module -> the project modules it imports at module level (not inside functions or
    ``if TYPE_CHECKING:``); ``from pkg import sub`` counts as importing ``pkg.sub``."""
    import ast
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    files = {}
    for pkg in ("uav_coop_env", "baselines", "training"):
        for f in (root / pkg).rglob("*.py"):
            name = ".".join(f.relative_to(root).with_suffix("").parts)
            files[name.removesuffix(".__init__")] = f
    graph: dict[str, set[str]] = {name: set() for name in files}
    for name, f in files.items():
        for node in ast.parse(f.read_text()).body:
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                subs = [f"{node.module}.{a.name}" for a in node.names]
                targets = [s for s in subs if s in files] or [node.module]
            else:
                continue
            graph[name] |= {t for t in targets if t in files and t != name}
    return graph


def test_no_import_cycle_anywhere():
    graph = _module_level_imports()
    state: dict[str, int] = {}  # 1: on the current path, 2: done

    def visit(module: str, path: list[str]) -> None:
        state[module] = 1
        for dep in sorted(graph[module]):
            assert state.get(dep) != 1, " -> ".join(path + [dep])
            if dep not in state:
                visit(dep, path + [dep])
        state[module] = 2

    for module in sorted(graph):
        if module not in state:
            visit(module, [module])
