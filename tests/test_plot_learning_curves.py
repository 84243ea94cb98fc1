"""``scripts/plot_learning_curves.py``: bins of a training log, the plot, and a clear error."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

from baselines.agents.ppo.training_log import LOG_FIELDS

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "plot_learning_curves.py"


def _log(run: Path, episodes: list[tuple[int, int, int, int]]) -> None:
    """Episodes as (ending step, cycles, satisfied, violation steps)."""
    run.mkdir(parents=True)
    with (run / "training_log.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=LOG_FIELDS)
        w.writeheader()
        for k, (t, cyc, sat, viol) in enumerate(episodes):
            row = dict.fromkeys(LOG_FIELDS, 0)
            row.update(timesteps=t, episode=k, cycles=cyc, satisfied=sat, violation_steps=viol)
            w.writerow(row)


def test_bins_by_the_step_an_episode_ends(tmp_path: Path) -> None:
    run = tmp_path / "run"
    # bin (0, 100]: two episodes, one violating; bin (100, 200]: empty; (200, 300]: two satisfied
    _log(run, [(50, 0, 0, 1), (100, 1, 0, 0), (250, 2, 1, 0), (300, 4, 1, 0)])
    out, js = tmp_path / "c.png", tmp_path / "c.json"
    argv = [sys.executable, str(SCRIPT), f"a run={run}", "--bin", "100", "--out", str(out)]
    done = subprocess.run([*argv, "--json", str(js)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert out.stat().st_size > 0
    c = json.loads(js.read_text())["curves"]["a run"]
    assert c == {
        "steps": [100, 300],
        "episodes": [2, 2],
        "cycles": [0.5, 3.0],
        "satisfied": [0.0, 1.0],
        "violating": [0.5, 0.0],
    }


def test_a_missing_log_is_named(tmp_path: Path) -> None:
    argv = [sys.executable, str(SCRIPT), f"x={tmp_path / 'nope'}", "--out", str(tmp_path / "c.png")]
    done = subprocess.run(argv, capture_output=True, text=True)
    assert done.returncode == 2 and "training_log.csv" in done.stderr
    assert not (tmp_path / "c.png").exists()
