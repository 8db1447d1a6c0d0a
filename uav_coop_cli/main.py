"""The ``uav-coop`` command line.

Subcommands: ``plan`` (the static cooperative planner on a scenario), ``evaluate`` (the
Monte Carlo comparison of the policies in ``baselines``) and ``train`` (PPO / SAC on the
parameter-shared VecEnv, ``training.train``; needs the ``train`` extra).
"""

from __future__ import annotations

import argparse
import ast
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from baselines.results_io import atomic_write_text
from uav_coop_env import __version__
from uav_coop_env.planning.plan_types import CooperativePlan
from uav_coop_env.plants import PLANTS
from uav_coop_env.sim.config import EnvConfig
from uav_coop_env.sim.scenarios import SCENARIOS
from uav_coop_env.tasks import task_names


def _train_config():
    """``training.config.TrainConfig``, imported when a subcommand needs it: the package never
    imports ``training`` or ``baselines`` at import time (they sit above it; the config
    itself needs no RL library)."""
    from training.config import TrainConfig

    return TrainConfig


def _add_plan(sub: argparse._SubParsersAction) -> None:
    """``uav-coop plan``."""
    plan = sub.add_parser("plan", help="run the static cooperative planner (Sec. 3.1.2)")
    plan.add_argument("--scenario", choices=tuple(SCENARIOS), default="paper",
                      help="; ".join(f"{k}: {v.description}" for k, v in SCENARIOS.items()))
    plan.add_argument("--n-uavs", type=int, default=4,
                      help="UAVs, where the scenario does not fix them")
    plan.add_argument("--seed", type=int, default=0, help="seed of a drawn scenario")
    plan.add_argument("--words", choices=("all", "paper"), default="all",
                      help="Dubins words: shortest of six, or the paper's Table 1 rule")
    plan.add_argument("--terminal-radius-m", type=float, default=None,
                      help="terminal ring radius, m (default: the scenario planner's)")
    plan.add_argument("--no-intermediate", action="store_true",
                      help="skip the intermediate point of Eq. (4)")
    plan.add_argument("--no-refine", action="store_true",
                      help="stop at the paper's 1-deg intermediate heading grid")
    plan.add_argument("--plot", metavar="PNG", help="draw the plan to this image file")
    plan.add_argument("--json", metavar="PATH", help="write the plan as JSON to this file")


def _add_evaluate(sub: argparse._SubParsersAction) -> None:
    """``uav-coop evaluate``."""
    ev = sub.add_parser("evaluate", help="run the policies on the same seeded trials")
    from baselines.registry import LEARNED_NAMES, POLICIES  # the policies' layer, for help

    ev.add_argument("--policies", default="dubins,pso,dubins-cpso,guidance",
                    help=f"comma-separated, from: {', '.join(POLICIES)} (scripted), "
                         f"{', '.join(LEARNED_NAMES)} (learned)")
    ev.add_argument("--task", metavar="NAME",
                    help="a task, e.g. windy or windy-v0 (" + ", ".join(task_names())
                         + "); default: none, the --scenario")
    ev.add_argument("--scenario", choices=tuple(SCENARIOS), default=None,
                    help="without --task: the scenario (default random); with it: an "
                         "override of the task's")
    ev.add_argument("--env", nargs="+", default=[], metavar="KEY=VALUE",
                    help="any EnvConfig field, e.g. wind_max_mps=10 turbulence=moderate "
                         "n_uavs=8 'bias_range=(0, 0.1)' (values as Python literals; bare "
                         "words are strings)")
    ev.add_argument("--trials", type=int, default=None,
                    help="default: the task's evaluation trials, else 50")
    ev.add_argument("--seed", type=int, default=None,
                    help="trial k uses env seed SEED + k (default: the task's evaluation "
                         "seed, else 0)")
    ev.add_argument("--plant", choices=tuple(PLANTS), default="six_dof")
    ev.add_argument("--workers", type=int, default=2,
                    help="worker processes (or a local Ray's CPUs); default 2")
    ev.add_argument("--backend", choices=("process", "ray"), default="process",
                    help="where trials run: a process pool (default) or Ray tasks (the "
                         "ray extra); the rows are the same")
    ev.add_argument("--address", default=None, metavar="ADDR",
                    help="with --backend ray: a running Ray cluster ('auto' or host:port); "
                         "default: a local Ray")
    ev.add_argument("--out", default="results", help="output folder (resumes if it exists)")
    ev.add_argument("--no-plots", action="store_true")


def _add_leaderboard(sub: argparse._SubParsersAction) -> None:
    """``uav-coop leaderboard``."""
    lb = sub.add_parser("leaderboard", help="every policy on every task: docs/leaderboard.md")
    lb.add_argument("--policies", default="",
                    help="comma-separated, as for evaluate (default: the scripted baselines "
                         "and every shipped model, the committed board's)")
    lb.add_argument("--tasks", default="", help="comma-separated task names (default: all: "
                                                 + ", ".join(task_names()) + ")")
    lb.add_argument("--plant", choices=tuple(PLANTS), default="six_dof")
    lb.add_argument("--trials", type=int, default=None,
                    help="trials per task (default: each task's evaluation trials)")
    lb.add_argument("--workers", type=int, default=2)
    lb.add_argument("--runs", default="leaderboard_runs",
                    help="folder of the per-task runs (the build resumes from it)")
    lb.add_argument("--out", default="docs/leaderboard",
                    help="path of the board without suffix: OUT.md and OUT.json")
    lb.add_argument("--update", action="store_true",
                    help="run only --tasks and keep the other tasks' entries of the board "
                         "at OUT (same plant and policies): a new task joins the board "
                         "without re-running the rest")


def _add_train(sub: argparse._SubParsersAction) -> None:
    """``uav-coop train``."""
    # Options left out stay out of the namespace (SUPPRESS): the JSON config, then the
    # TrainConfig defaults fill them, and a given flag always wins.
    tr = sub.add_parser("train", help="train a parameter-shared PPO / SAC policy",
                        argument_default=argparse.SUPPRESS)
    d = _train_config()()  # the defaults shown by train --help
    tr.add_argument("--algo", choices=("ppo", "sac"), help=f"default {d.algo}")
    tr.add_argument("--plant", choices=tuple(PLANTS), help=f"default {d.plant}")
    tr.add_argument("--scenario", choices=tuple(SCENARIOS), help=f"default {d.scenario}")
    tr.add_argument("--action-mode", choices=("residual", "absolute"),
                    help=f"default {d.action_mode}")
    tr.add_argument("--timesteps", type=int,
                    help=f"agent-steps of experience (default {d.timesteps})")
    tr.add_argument("--n-envs", type=int,
                    help=f"teams B stepped together, B * N sub-envs (default {d.n_envs})")
    tr.add_argument("--seed", type=int, help=f"default {d.seed}")
    tr.add_argument("--out", help="run folder (default runs/ALGO); resumes")
    tr.add_argument("--config", metavar="JSON",
                    help="TrainConfig fields as a JSON file (command-line flags win)")
    tr.add_argument("--eval-freq", type=int, help=f"default {d.eval_freq}")
    tr.add_argument("--eval-episodes", type=int, help=f"default {d.eval_episodes}")
    tr.add_argument("--plan-pool", type=int, help=f"default {d.plan_pool}")


def _add_export_model(sub: argparse._SubParsersAction) -> None:
    """``uav-coop export-model``."""
    ex = sub.add_parser("export-model", help="convert a trusted SB3 zip into the safe model "
                        "format (.safetensors + .json)")
    ex.add_argument("algo", choices=("ppo", "sac"))
    ex.add_argument("zip", help="the SB3 zip; loading it unpickles Python objects, so only a "
                    "file you trust")


def _build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="uav-coop", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"uav-coop {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for add in (_add_plan, _add_evaluate, _add_leaderboard, _add_train, _add_export_model):
        add(sub)
    return parser


def plan_to_dict(plan: CooperativePlan) -> dict:
    """JSON-ready summary of a plan (SI units; headings in degrees where named ``_deg``)."""
    def deg(a: float) -> float:
        return float(np.rad2deg(np.mod(a, 2 * np.pi)))

    return {
        "target_m": list(plan.target),
        "ring_radius_m": plan.ring_radius_m,
        "ring_rotation_deg": deg(plan.ring_rotation_rad),
        "arrival_time_s": plan.arrival_time_s,
        "length_spread_m": plan.length_spread_m,
        "length_variance_m2": plan.length_variance_m2,
        "stage_spreads_m": dict(plan.stage_spreads_m),
        "uavs": [{
            "start_m": list(u.start[:2]), "start_heading_deg": deg(u.start[2]),
            "slot_index": u.slot_index, "slot_m": list(u.slot[:2]),
            "slot_heading_deg": deg(u.slot[2]), "turn_radius_m": u.turn_radius_m,
            "words": list(u.path.words),
            "intermediate_m": None if u.intermediate is None else list(u.intermediate[:2]),
            "intermediate_heading_deg": None if u.intermediate is None else deg(u.intermediate[2]),
            "segment_lengths_m": [s.length for s in u.path.segments],
            "length_m": u.length_m,
        } for u in plan.uavs],
    }


def format_plan(plan: CooperativePlan, heading: str) -> str:
    """Human-readable table of a plan."""
    d = plan_to_dict(plan)
    lines = [heading,
             f"terminal ring: radius {d['ring_radius_m']:.1f} m, rotation "
             f"{d['ring_rotation_deg']:.1f} deg, target ({d['target_m'][0]:.1f}, "
             f"{d['target_m'][1]:.1f}) m",
             f"{'uav':>3} {'slot':>4} {'slot x, z (m)':>20} {'slot psi':>8} {'R (m)':>8} "
             f"{'words':>9} {'mid psi':>8} {'segments (m)':>20} {'length (m)':>12}"]
    for i, u in enumerate(d["uavs"]):
        mid_psi = u["intermediate_heading_deg"]
        mid = "-" if mid_psi is None else f"{mid_psi:.3f}"
        segs = " + ".join(f"{v:.1f}" for v in u["segment_lengths_m"])
        sx, sz = u["slot_m"]
        lines.append(f"{i + 1:>3} {u['slot_index']:>4} {sx:>9.1f},{sz:>10.1f}"
                     f" {u['slot_heading_deg']:>8.1f} {u['turn_radius_m']:>8.1f} "
                     f"{'+'.join(u['words']):>9} {mid:>8} {segs:>20} {u['length_m']:>12.4f}")
    stages = " -> ".join(f"{k} {v:.4g} m" for k, v in d["stage_spreads_m"].items())
    lines += [f"length spread: {d['length_spread_m']:.3g} m (variance "
              f"{d['length_variance_m2']:.3g} m^2)",
              f"spread after each stage: {stages}",
              f"planned common arrival: {d['arrival_time_s']:.2f} s at "
              f"{plan.nominal_speed_mps:.0f} m/s"]
    return "\n".join(lines)


def _run_plan(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from uav_coop_env.sim.plan_pool import draw_scenario, plan_for

    spec = SCENARIOS[args.scenario]
    n_uavs = spec.n_uavs if spec.n_uavs is not None else args.n_uavs
    try:
        planner = replace(spec.planner(), words=args.words,
                          use_intermediate_point=not args.no_intermediate,
                          refine_intermediate_heading=not args.no_refine)
        if args.terminal_radius_m is not None:
            planner = replace(planner, terminal_radius_m=args.terminal_radius_m)
        config = EnvConfig(scenario=args.scenario, n_uavs=n_uavs, planner=planner)
        # Arcs must be flyable in the scenario's strongest wind (plan_pool.design_wind_mps).
        plan = plan_for(config, draw_scenario(config, np.random.default_rng(args.seed)))
    except ValueError as exc:
        raise SystemExit(f"uav-coop plan: {exc}") from exc
    heading = f"Static cooperative plan: scenario {args.scenario!r}"
    heading += " (Table 2)" if spec.fixed else f", seed {args.seed}, {n_uavs} UAVs"
    print(format_plan(plan, f"{heading}, words={args.words}"))
    if args.json:
        atomic_write_text(args.json, json.dumps(plan_to_dict(plan), indent=2) + "\n")
        print(f"wrote {args.json}")
    if args.plot:
        from baselines.harness.plots import plot_plan, save_figure

        save_figure(plot_plan(plan), args.plot)
        print(f"wrote {args.plot}")
    return 0


def parse_env_overrides(items: Sequence[str]) -> tuple[tuple[str, Any], ...]:
    """``KEY=VALUE`` strings as (key, value) pairs: each value a Python literal (numbers,
    tuples, None, True), else the string itself. Keys are checked by ``EnvConfig``."""
    pairs = []
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"--env takes KEY=VALUE; got {item!r}")
        try:
            value = ast.literal_eval(text.strip())
        except (ValueError, SyntaxError):
            value = text.strip()
        pairs.append((key.strip(), value))
    return tuple(pairs)


def _run_evaluate(args: argparse.Namespace) -> int:
    from baselines.harness.monte_carlo import (
        CorruptResultsError,
        EvalConfig,
        FolderInUseError,
        ResumeMismatchError,
        evaluate,
        summary_markdown,
    )

    try:
        config = EvalConfig(policies=tuple(p.strip() for p in args.policies.split(",") if p),
                            task=args.task, scenario=args.scenario,
                            env=parse_env_overrides(args.env), trials=args.trials,
                            seed=args.seed, plant=args.plant, workers=args.workers,
                            out=args.out, backend=args.backend, address=args.address)
    except (ValueError, TypeError) as exc:
        raise SystemExit(f"uav-coop evaluate: {exc}") from exc
    start = time.perf_counter()
    try:
        summary = evaluate(config, plots=not args.no_plots)
    except (ResumeMismatchError, FolderInUseError, CorruptResultsError) as exc:
        raise SystemExit(f"uav-coop evaluate: {exc}") from exc
    print(summary_markdown(summary, config))
    print(f"wrote {args.out}/episodes.csv, summary.md, summary.json"
          + ("" if args.no_plots else ", trajectories_paper.png, distributions.png")
          + f" in {time.perf_counter() - start:.1f} s")
    return 0


def _run_leaderboard(args: argparse.Namespace) -> int:
    from baselines.harness.leaderboard import (
        DEFAULT_POLICIES,
        LeaderboardConfig,
        build_leaderboard,
        headline_markdown,
    )
    from baselines.harness.monte_carlo import (
        CorruptResultsError,
        FolderInUseError,
        ResumeMismatchError,
    )

    def names(text: str) -> tuple[str, ...]:
        return tuple(p.strip() for p in text.split(",") if p.strip())

    start = time.perf_counter()
    try:
        config = LeaderboardConfig(policies=names(args.policies) or DEFAULT_POLICIES,
                                   tasks=names(args.tasks),
                                   plant=args.plant, trials=args.trials,
                                   workers=args.workers, runs=args.runs, out=args.out,
                                   update=args.update)
        for task in config.tasks:
            config.eval_config(task)  # every run's options checked before any runs
        board = build_leaderboard(config)
    except (ValueError, TypeError, ResumeMismatchError, FolderInUseError,
            CorruptResultsError) as exc:
        raise SystemExit(f"uav-coop leaderboard: {exc}") from exc
    print(headline_markdown(board))
    print(f"wrote {args.out}.md and {args.out}.json in {time.perf_counter() - start:.1f} s")
    return 0


def _run_train(args: argparse.Namespace) -> int:
    try:
        import stable_baselines3  # noqa: F401
        import torch  # noqa: F401
    except ImportError as exc:
        raise SystemExit(f"uav-coop train needs the train extra ({exc.name} is missing): "
                         f"pip install torch==2.13.0 && pip install -e '.[train]'") from exc
    from training.train import train

    given = vars(args)
    fields = _read_json_object(given.pop("config"), "uav-coop train --config") \
        if "config" in given else {}
    given.pop("command")
    fields.update(given)
    train_config = _train_config()
    fields.setdefault("out", f"runs/{fields.get('algo', train_config().algo)}")
    try:
        config = train_config.from_dict(fields)
    except ValueError as exc:
        raise SystemExit(f"uav-coop train: {exc}") from exc
    try:
        info = train(config)
    except ValueError as exc:
        raise SystemExit(f"uav-coop train: {exc}") from exc
    print(json.dumps(info["final_eval"], indent=2))
    print(f"wrote {config.out}/model.safetensors + model.json after {info['num_timesteps']} "
          f"timesteps")
    return 0


def _read_json_object(path: str, who: str) -> dict:
    """The JSON object in ``path``; a missing, unreadable or malformed file exits with a
    message naming it (no traceback)."""
    try:
        data = json.loads(Path(path).read_text())
    except OSError as exc:
        raise SystemExit(f"{who}: cannot read {path}: {exc.strerror}") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise SystemExit(f"{who}: {path} is not valid JSON: {exc}") from None
    if not isinstance(data, dict):
        raise SystemExit(f"{who}: {path} must hold a JSON object of field names and values")
    return data


def _run_export_model(args: argparse.Namespace) -> int:
    try:
        import stable_baselines3  # noqa: F401
    except ImportError as exc:
        raise SystemExit("uav-coop export-model needs the train extra: pip install "
                         "torch==2.13.0 && pip install -e '.[train]'") from exc
    from baselines.policy_file import read_metadata
    from training.export import export_sb3_zip

    zip_path = Path(args.zip)
    if zip_path.suffix != ".zip" or not zip_path.is_file():
        raise SystemExit(f"uav-coop export-model: no SB3 zip {zip_path}")
    meta_path = zip_path.with_suffix(".json")
    meta = read_metadata(meta_path) if meta_path.exists() else {}
    n_neighbors = meta.get("config", {}).get("env", {}).get("n_neighbors",
                                                               EnvConfig().n_neighbors)
    out = export_sb3_zip(args.algo, zip_path, n_neighbors, meta)
    print(f"wrote {out} and {out.with_suffix('.json')}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``uav-coop`` console script."""
    args = _build_parser().parse_args(argv)
    if args.command == "plan":
        return _run_plan(args)
    if args.command == "evaluate":
        return _run_evaluate(args)
    if args.command == "train":
        return _run_train(args)
    if args.command == "leaderboard":
        return _run_leaderboard(args)
    if args.command == "export-model":
        return _run_export_model(args)
    raise AssertionError(f"unhandled command {args.command}")  # pragma: no cover


if __name__ == "__main__":
    sys.exit(main())
