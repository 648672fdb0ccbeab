"""The ROS fuzz of test/test_fuzz_ros.py at full size: 10,000 hostile messages per input topic
of robot_sim and of kinematic_controller, paced so that none is dropped.

Runs the two tests in a pytest subprocess with FUZZ_ROUNDS=10000 (the test suite runs 500)
and reports their summary lines: messages per topic, refusals, the rate achieved.
Run alone: python -m benchmarks.fuzz_ros
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import benchmarks  # noqa: F401 - isolates ROS before anything starts

ROOT = Path(__file__).resolve().parents[1]
ROUNDS = 10_000
COLUMNS = [("node", "node"), ("messages", "messages"), ("seconds", "s"), ("rate", "msg/s"), ("result", "result")]


def run(rounds: int = ROUNDS) -> dict[str, Any]:
    started = time.monotonic()
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-s", "-p", "no:cacheprovider", "test/test_fuzz_ros.py"],
        cwd=ROOT,
        env=dict(os.environ, FUZZ_ROUNDS=str(rounds)),
        capture_output=True,
        text=True,
        timeout=3600,
    )
    lines = [line for line in result.stdout.splitlines() if " fuzz: " in line]
    rows, notes = [], []
    for line in lines:
        node = line.split(" fuzz: ")[0]
        found = re.search(r"(\d+) messages in ([\d.]+) s \((\d+) /s\)", line)
        rows.append(
            {
                "node": node,
                "messages": int(found.group(1)),
                "seconds": float(found.group(2)),
                "rate": int(found.group(3)),
                "result": "passed",
            }
        )
        notes.append(line)
    if result.returncode != 0:
        rows.append({"node": "pytest", "messages": 0, "seconds": 0.0, "rate": 0, "result": "FAILED"})
        notes += result.stdout.splitlines()[-15:]
    return {
        "title": f"Fuzz through ROS: {rounds} messages per input topic, paced, none dropped",
        "columns": COLUMNS,
        "rows": rows,
        "notes": notes + [f"pytest exit {result.returncode}, {time.monotonic() - started:.0f} s"],
    }


if __name__ == "__main__":
    from benchmarks.report import render

    print(render(run()))
