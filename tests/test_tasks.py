"""Tasks: frozen and versioned, reachable from every face and the harness; the leaderboard
(reduced: two trials per task on the point mass) and its Wilson intervals."""

from __future__ import annotations

import dataclasses
import json
import math

import gymnasium
import numpy as np
import pytest

from baselines.harness.leaderboard import LeaderboardConfig, build_leaderboard, wilson_interval
from baselines.harness.monte_carlo import EvalConfig, ResumeMismatchError, evaluate, read_rows
from uav_coop_cli.main import parse_env_overrides
from uav_coop_env import uav_coop_v0
from uav_coop_env.envs.vector import CoopVecEnv
from uav_coop_env.sim.config import EnvConfig
from uav_coop_env.tasks import (
    TASKS,
    TaskSpec,
    config_digest,
    get_task,
    make_config,
    overrides_of,
    register_task,
    task_names,
)

#: Every task's full configuration, pinned. A change here is a new task version: register
#: ``name-v(N+1)`` and leave the old one as it is.
PINNED = {
    "paper-v0": "42d1095fbdca",
    "random-v0": "f0a4e127f95b",
    "windy-v0": "bf799b5fd8bf",
    "crowded-n8-v0": "e478d413a4f9",
    "crowded-n16-v0": "e3237ca8751b",
    "crowded-n8-v1": "cb720b11f012",
    "crowded-n16-v1": "7008ee270ff1",
    "crowded-n8-v2": "50865375952a",
    "crowded-n16-v2": "6aff6cd7db14",
    "crowded-n8-v3": "103c5e9acd37",
    "crowded-n16-v3": "994483b7334c",
    "crowded-n8-v4": "ad8188ab6fdf",
    "crowded-n16-v4": "258fd50ccf61",
    "crowded-n16-v5": "8a34f7213793",
    "crowded-n16-v6": "2ea08c2be5ab",
    "faults-v0": "7658260b8da8",
    "faults-lost-v0": "d35224100e27",
    "comms-v0": "518618e77732",
    "random-v1": "8bbf40ef6566",
    "windy-v1": "1192e82c2fed",
    "faults-v1": "fffe459b86e4",
    "faults-lost-v1": "abd4061ac291",
    "comms-v1": "33e88cab622d",
}


def test_every_task_is_pinned_to_its_full_configuration():
    assert set(TASKS) == set(PINNED)
    for name, spec in TASKS.items():
        assert config_digest(make_config(task=name), spec) == PINNED[name], name


def test_every_task_has_a_card_with_its_seeds():
    from pathlib import Path

    docs = Path(__file__).resolve().parent.parent / "docs"
    cards = (docs / "tasks.md").read_text() + (docs / "crowded.md").read_text()
    for name, spec in TASKS.items():
        assert f"`{name}`" in cards, name
        assert f"{spec.eval_seed:,}" in cards, name


def test_options_that_act_only_when_switched_on_enter_the_digest_only_then():
    # deconflict_swaps does nothing unless planner.deconflict is on (ACTS_ONLY_WITH): v0
    # tasks, which leave it off, keep their digests; a task that switches it on sees it.
    off = get_task("crowded-n8-v0")
    on = get_task("crowded-n8-v1")
    base_off = make_config(task="crowded-n8-v0")
    assert config_digest(base_off, off) == config_digest(
        make_config(task="crowded-n8-v0", planner={"deconflict_swaps": 3}), off)
    base_on = make_config(task="crowded-n8-v1")
    assert config_digest(base_on, on) != config_digest(
        make_config(task="crowded-n8-v1",
                              planner={"deconflict": True, "deconflict_swaps": 3}), on)


def test_the_digest_sees_defaults_and_seeds():
    spec = get_task("random")
    base = make_config(task="random")
    assert config_digest(base, spec) != config_digest(
        make_config(task="random", capture_radius_m=99.0), spec)
    moved = TaskSpec(**{**spec.__dict__, "env": dict(spec.env), "eval_seed": 2_900_000})
    assert config_digest(base, spec) != config_digest(base, moved)


@pytest.mark.parametrize("name", sorted(PINNED))
def test_every_face_builds_every_task(name):
    spec = TASKS[name]
    parallel = uav_coop_v0.parallel_env(task=name, plant="point_mass")
    obs, _ = parallel.reset(seed=spec.eval_seed)
    assert parallel.config.task == name and len(obs) == parallel.config.n_uavs
    for key, value in spec.env.items():
        if key != "planner":
            got = getattr(parallel.config, key)
            assert got == (tuple(value) if isinstance(value, list) else value), key
    vec = CoopVecEnv(2, task=name, plant="point_mass")
    assert vec.num_envs == 2 * parallel.config.n_uavs and vec.reset().shape[0] == vec.num_envs
    central = gymnasium.make("UAVCoop-v0", task=name, plant="point_mass")
    central.reset(seed=1)
    assert central.unwrapped.config.task == name


def test_a_nested_dict_beside_a_task_updates_the_tasks_own_field_by_field():
    from uav_coop_env.planning import PlannerConfig
    from uav_coop_env.tasks import overrides_of

    spec = get_task("crowded-n16-v2")
    config = make_config(task="crowded-n16-v2", planner={"deconflict_swaps": 96})
    for key, value in spec.env["planner"].items():  # the task's own planner fields kept
        assert getattr(config.planner, key) == value, key
    assert config.planner.deconflict_swaps == 96
    assert set(overrides_of(config)) == {"planner"}
    windy = make_config(task="windy-v0", planner={"deconflict": True})
    assert windy.planner.min_turn_radius_m == 1300.0 and windy.planner.deconflict
    # An instance replaces the task's planner whole.
    whole = make_config(task="crowded-n16-v2", planner=PlannerConfig())
    assert not whole.planner.deconflict


def test_task_names_resolve_to_the_newest_version_and_errors_name_the_choices():
    assert get_task("windy").full_name == "windy-v1" == get_task("windy-v1").full_name
    assert get_task("windy-v0").full_name == "windy-v0"
    assert get_task("random").full_name == "random-v1"
    newest = {}
    for name in PINNED:  # PINNED lists the ladder in order, later versions after earlier
        newest[TASKS[name].name] = name
    assert task_names() == tuple(newest.values())
    assert get_task("crowded-n8").full_name == "crowded-n8-v4"
    assert get_task("crowded-n16").full_name == "crowded-n16-v6"
    with pytest.raises(ValueError, match="windy-v0"):
        get_task("gale")
    with pytest.raises(ValueError, match="task"):
        make_config(task="gale")
    with pytest.raises(ValueError, match="already registered"):
        register_task(TASKS["windy-v0"])
    with pytest.raises(ValueError, match="overlap"):
        register_task(TaskSpec(name="other", version=0, env={}, description="", tests="",
                               why_hard="", eval_seed=TASKS["windy-v0"].eval_seed + 5))
    with pytest.raises(ValueError, match="version suffix"):
        TaskSpec(name="windy-v1", version=1, env={}, description="", tests="", why_hard="",
                 eval_seed=2_950_000)


def test_keywords_beside_a_task_override_it_and_are_reported():
    env = uav_coop_v0.parallel_env(task="windy", plant="point_mass", n_uavs=6,
                                   wind_max_mps=7.0)
    assert env.config.turbulence == "moderate" and env.config.n_uavs == 6
    assert overrides_of(env.config) == {"plant": "point_mass", "n_uavs": 6,
                                        "wind_max_mps": 7.0}
    assert overrides_of(make_config(task="windy")) == {}
    assert overrides_of(EnvConfig()) == {}


def test_crowded_starts_come_from_a_narrow_sector():
    env = uav_coop_v0.parallel_env(task="crowded-n16-v0", plant="point_mass")
    for seed in range(3):
        env.reset(seed=seed)
        starts = env.unwrapped.scenario.starts
        bearing = np.degrees(np.arctan2(starts[:, 1], starts[:, 0]))
        assert starts.shape == (16, 3) and np.all(np.abs(bearing) <= 10.0 + 1e-9)
        gaps = np.linalg.norm(starts[:, None, :2] - starts[None, :, :2], axis=-1)
        assert gaps[~np.eye(16, dtype=bool)].min() >= 500.0


def test_windy_episodes_fly_in_turbulence_and_gusts():
    env = uav_coop_v0.parallel_env(task="windy", plant="point_mass")
    env.reset(seed=3)
    winds = []
    for _ in range(40):
        env.step({a: np.zeros(2, np.float32) for a in env.agents})
        winds.append(env.unwrapped.core._disturbance.wind_mps[0].copy())
    assert np.std(np.array(winds)[:, :, :2], axis=0).min() > 0.05  # the air mass moves


def test_the_harness_records_task_version_and_overrides_and_refuses_other_runs(tmp_path):
    config = EvalConfig(policies=("dubins",), task="windy", trials=2, plant="point_mass",
                        env=(("wind_max_mps", 8.0),), workers=1, out=str(tmp_path))
    assert config.seed == TASKS["windy-v1"].eval_seed
    evaluate(config, progress=False, plots=False)
    rows = read_rows(tmp_path / "episodes.csv")
    assert [r["task"] for r in rows] == ["windy-v1"] * 2
    assert json.loads(rows[0]["overrides"]) == {"wind_max_mps": 8.0}
    assert [r["seed"] for r in rows] == [config.seed, config.seed + 1]
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["config"]["task"] == "windy-v1"
    other = EvalConfig(policies=("dubins",), task="windy", trials=2, plant="point_mass",
                       env=(("wind_max_mps", 9.0),), workers=1, out=str(tmp_path))
    with pytest.raises(ResumeMismatchError, match="overrides"):
        evaluate(other, progress=False, plots=False)
    with pytest.raises(ValueError, match="turbulence"):
        EvalConfig(task="windy", env=(("turbulence", "extreme"),))
    with pytest.raises(ValueError, match="unknown keyword"):
        EvalConfig(task="windy", env=(("wnd", 3),))


def test_cli_env_overrides_parse_python_literals():
    assert parse_env_overrides(["n_uavs=8", "turbulence=moderate", "bias_range=(0, 0.1)",
                                "render_mode=None"]) == (
        ("n_uavs", 8), ("turbulence", "moderate"), ("bias_range", (0, 0.1)),
        ("render_mode", None))
    with pytest.raises(ValueError, match="KEY=VALUE"):
        parse_env_overrides(["n_uavs"])


def _wilson_by_bisection(k, n, z=1.959963984540054):
    """The interval's definition solved numerically: the p with |k/n - p| = z sd(p)."""
    def root(lo, hi, sign):
        f = lambda p: sign * ((k / n - p) ** 2 - z * z * p * (1 - p) / n)  # noqa: E731
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if f(mid) > 0 else (lo, mid)
        return 0.5 * (lo + hi)
    p = k / n
    lower = 0.0 if k == 0 else root(0.0, p, 1.0)
    upper = 1.0 if k == n else root(p, 1.0, -1.0)
    return lower, upper


@pytest.mark.parametrize("k, n", [(8, 10), (0, 100), (100, 100), (57, 100), (1, 3)])
def test_wilson_interval_solves_its_definition(k, n):
    assert wilson_interval(k, n) == pytest.approx(_wilson_by_bisection(k, n), abs=1e-9)


def test_wilson_interval_rejects_impossible_counts():
    with pytest.raises(ValueError):
        wilson_interval(3, 2)
    with pytest.raises(ValueError):
        wilson_interval(0, 0)


def test_reduced_leaderboard_covers_every_policy_and_task(tmp_path):
    config = LeaderboardConfig(policies=("dubins", "guidance"), plant="point_mass", trials=2,
                               workers=1, runs=str(tmp_path / "runs"),
                               out=str(tmp_path / "board"))
    board = build_leaderboard(config, progress=False)
    assert list(board["tasks"]) == list(task_names())
    text = (tmp_path / "board.md").read_text()
    assert json.loads((tmp_path / "board.json").read_text()) == board
    for task, t in board["tasks"].items():
        assert f"`{task}`" in text and t["eval_seed"] == TASKS[task].eval_seed
        for entry in t["policies"].values():
            n = entry["trials"]
            assert n == 2 and entry["goal"] <= entry["successes"] <= entry["all_arrived"] <= n
            lo, hi = entry["success_ci95"]
            assert lo <= entry["success_rate"] <= hi and entry["collisions"] <= n
            spread = entry["arrival_time_spread_s"]
            assert (spread is None) == (entry["all_arrived"] == 0)
            assert spread is None or math.isfinite(spread["worst"])
    # Guidance flies the random task's two trials inside the envelope (a floor, not a record).
    assert board["tasks"]["random-v1"]["policies"]["guidance"]["successes"] == 2

    # An update re-runs one task (here in a fresh runs folder) and keeps the others' entries:
    # the same board as the full build, up to the decision times measured anew.
    updated = build_leaderboard(dataclasses.replace(
        config, tasks=("random",), update=True, runs=str(tmp_path / "runs2")), progress=False)
    assert list(updated["tasks"]) == list(task_names())
    assert (tmp_path / "runs2" / "random-v1_point_mass").is_dir()
    assert not (tmp_path / "runs2" / "windy-v1_point_mass").exists()

    def untimed(b):
        return {t: {p: {k: v for k, v in e.items() if k != "decision_ms"}
                    for p, e in entry["policies"].items()} for t, entry in b["tasks"].items()}
    assert untimed(updated) == untimed(board)
    for bad, match in (({"plant": "six_dof"}, "plant"), ({"policies": ("dubins",)}, "policies"),
                       ({"out": str(tmp_path / "nothing")}, "cannot read")):
        with pytest.raises(ValueError, match=match):
            build_leaderboard(dataclasses.replace(config, tasks=("random",), update=True,
                                                  **bad), progress=False)


def test_the_published_leaderboard_is_the_committed_board():
    """README's headline and docs/leaderboard.md are what ``uav-coop leaderboard`` wrote."""
    from pathlib import Path

    from baselines.harness.leaderboard import board_markdown, headline_markdown

    root = Path(__file__).resolve().parent.parent
    board = json.loads((root / "docs" / "leaderboard.json").read_text())
    assert (root / "docs" / "leaderboard.md").read_text() == board_markdown(board)
    assert headline_markdown(board) in (root / "README.md").read_text()
    assert set(board["tasks"]) == set(task_names())  # every task is on the board
    from baselines.harness.leaderboard import DEFAULT_POLICIES  # what a plain rebuild flies
    assert all(list(t["policies"]) == list(DEFAULT_POLICIES) for t in board["tasks"].values())
    for name, t in board["tasks"].items():  # every policy on all of a task's trials
        assert {e["trials"] for e in t["policies"].values()} == {TASKS[name].eval_trials}
