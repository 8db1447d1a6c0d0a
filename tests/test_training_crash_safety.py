"""``uav-coop train`` under crashes: a SIGKILL mid-run, then the same command, continues the
checkpoint history and ``eval.csv`` without gaps or duplicates; cut or corrupt config,
checkpoint and results files are refused naming the file and are left as they were; a
checkpoint holding code is refused unread."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

from uav_coop_cli.main import main  # noqa: E402

FREQ = 1024  # evaluations and checkpoints every FREQ timesteps (8 sub-envs: 128 steps)


def _args(out: Path, timesteps: int, cfg: Path) -> list[str]:
    return ["train", "--algo", "ppo", "--seed", "2", "--out", str(out), "--timesteps",
            str(timesteps), "--n-envs", "2", "--plan-pool", "8", "--eval-freq", str(FREQ),
            "--eval-episodes", "1", "--config", str(cfg)]


@pytest.fixture
def cfg(tmp_path) -> Path:
    path = tmp_path / "cfg.json"
    path.write_text(json.dumps({"checkpoint_freq": FREQ, "n_steps": 64, "batch_size": 256,
                                "eval_plants": ["point_mass"]}))
    return path


def _evaluated(out: Path) -> list[int]:
    with (out / "eval.csv").open() as f:
        return [int(float(r["timesteps"])) for r in csv.DictReader(f)]


def _history(out: Path) -> list[int]:
    return json.loads((out / "checkpoint.json").read_text())["history"]


def test_sigkill_mid_run_then_the_same_command_continues_without_gaps(tmp_path, cfg):
    steps = 6 * FREQ
    whole = tmp_path / "whole"
    assert main(_args(whole, steps, cfg)) == 0
    expected = [FREQ * k for k in range(1, 7)]
    assert _evaluated(whole) == expected and _history(whole) == expected

    killed = tmp_path / "killed"
    command = [sys.executable, "-m", "uav_coop_cli.main", *_args(killed, steps, cfg)]
    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            env={**os.environ, "PYTHONPATH": str(Path.cwd())})
    deadline = time.monotonic() + 180
    while time.monotonic() < deadline and proc.poll() is None:
        ckpt = killed / "checkpoint.json"
        if ckpt.exists() and json.loads(ckpt.read_text() or "{}").get("num_timesteps", 0) \
                >= 2 * FREQ:
            break
        time.sleep(0.02)
    assert proc.poll() is None, "the run ended before it could be killed"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    reached = _history(killed)[-1]
    assert 2 * FREQ <= reached < steps

    assert main(_args(killed, steps, cfg)) == 0  # the same command resumes
    assert _evaluated(killed) == expected  # each evaluation once, none missing
    assert _history(killed) == expected
    assert sorted(int(p.stem) for p in (killed / "evaluations").glob("*.safetensors")) == \
        expected
    assert (killed / "logs" / f"from_{reached}").is_dir()
    info = json.loads((killed / "model.json").read_text())
    assert info["num_timesteps"] == steps and info["model_timesteps"] in expected


def test_evaluations_after_the_checkpoint_are_made_again_once(tmp_path, cfg):
    """A kill between an evaluation and the checkpoint after it leaves a row (and snapshot)
    beyond the resume point: the resumed run drops and redoes it, never doubles it."""
    run = tmp_path / "r"
    assert main(_args(run, 2 * FREQ, cfg)) == 0
    rows = (run / "eval.csv").read_text().splitlines()
    later = rows[-1].split(",", 1)
    (run / "eval.csv").write_text("\n".join([*rows, f"{3 * FREQ},{later[1]}"]) + "\n")
    snap = run / "evaluations" / f"{2 * FREQ}.safetensors"
    (run / "evaluations" / f"{3 * FREQ}.safetensors").write_bytes(snap.read_bytes())
    (run / "evaluations" / f"{3 * FREQ}.json").write_text(snap.with_suffix(".json").read_text())
    assert main(_args(run, 4 * FREQ, cfg)) == 0
    assert _evaluated(run) == [FREQ, 2 * FREQ, 3 * FREQ, 4 * FREQ]
    assert _history(run) == [FREQ, 2 * FREQ, 3 * FREQ, 4 * FREQ]


class _Payload:
    """Unpickling this object would create a file: the marker of code having run."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (Path.touch, (self.marker,))


@pytest.mark.parametrize("damage", ["cut_config", "cut_checkpoint", "code_checkpoint",
                                    "foreign_eval_csv", "cut_eval_csv"])
def test_a_damaged_run_folder_is_refused_naming_the_file(tmp_path, cfg, damage):
    import torch

    run = tmp_path / "r"
    assert main(_args(run, FREQ, cfg)) == 0
    marker = tmp_path / "code_ran"
    name, content = {
        "cut_config": ("config.json", (run / "config.json").read_bytes()[:40]),
        "cut_checkpoint": ("checkpoint.pt", (run / "checkpoint.pt").read_bytes()[:3000]),
        "code_checkpoint": ("checkpoint.pt", None),
        "foreign_eval_csv": ("eval.csv", b"step,score\n1,2\n"),
        "cut_eval_csv": ("eval.csv", (run / "eval.csv").read_bytes()[:-20]),
    }[damage]
    if content is None:
        torch.save({"format": 1, "payload": _Payload(marker)}, run / name)
        content = (run / name).read_bytes()
    else:
        (run / name).write_bytes(content)
    before = {p.name: p.read_bytes() for p in run.iterdir() if p.is_file()}
    with pytest.raises(SystemExit, match=name.replace(".", r"\.")) as err:
        main(_args(run, 2 * FREQ, cfg))
    assert "Traceback" not in str(err.value)
    assert not marker.exists()  # nothing in the file was run
    assert {p.name: p.read_bytes() for p in run.iterdir() if p.is_file()} == before


def test_a_malformed_config_file_is_named(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"timesteps": 10')
    with pytest.raises(SystemExit, match="bad.json is not valid JSON"):
        main(["train", "--config", str(bad), "--out", str(tmp_path / "r")])
    with pytest.raises(SystemExit, match="cannot read"):
        main(["train", "--config", str(tmp_path / "missing.json"), "--out",
              str(tmp_path / "r")])
    assert not (tmp_path / "r").exists()
