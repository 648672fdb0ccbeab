"""CPU overload: two busy loops, one per core, for 10 s during Example 1 in real time at 100 Hz
(the real executables). No crash, no NaN, no position or velocity beyond its limit; every
watchdog trip the monitor sees is counted in robot_sim's /diagnostics; after the hog the
commands flow at the sim's rate again and the run is converged.

Marked `soak`: it loads the whole machine for 10 s, so `make bench` runs it (`pytest -m soak`),
not `make test`.
"""

from __future__ import annotations

import itertools
import subprocess
import sys
import time

import numpy as np
import pytest
from fault_graph import DT, FaultGraph

#: serial: the CPU hog is the only load; under pytest-xdist no other test runs beside it.
pytestmark = [pytest.mark.process, pytest.mark.soak, pytest.mark.serial]

HOG = 10.0  # [s]
#: A busy loop that ends by itself after HOG seconds (and is killed in the teardown anyway).
BUSY = f"import time\nend = time.monotonic() + {HOG}\nwhile time.monotonic() < end:\n    pass\n"


def _trips(states) -> int:
    """Watchdog trips seen in the states: a moving robot whose velocity becomes exactly zero
    (the trip zeroes it; the law's own commands near convergence are small, not zero)."""
    moving = [bool(np.any(state.qd)) for state in states]
    return sum(1 for before, now in itertools.pairwise(moving) if before and not now)


def test_a_cpu_hog_on_both_cores_during_a_100_hz_run(graph, tmp_path):
    run = FaultGraph(graph, tmp_path)
    hogs: list[subprocess.Popen] = []
    try:
        run.start_example()
        started = time.monotonic()
        hogs = [subprocess.Popen([sys.executable, "-c", BUSY]) for _ in range(2)]
        converge = run.converge(timeout=HOG + 20.0)  # Example 1 under the hog
        run.wait(lambda: all(hog.poll() is not None for hog in hogs), HOG + 10.0, "the hogs to end")
        ended = time.monotonic()
        run.graph.spin_for(2.5)  # two /diagnostics periods after the hog
        alive = run.alive()
        assert all(code is None for code in alive.values()), f"a node died under the hog: {alive}\n{run.logs()}"
        run.assert_states_valid()
        # Tracking after the hog: commands at the sim's rate, the robot converged, no trip held.
        after = [c for c in run.commands if ended + 0.5 < c.wall < ended + 2.0]
        assert len(after) >= 0.5 * 1.5 / DT, f"only {len(after)} commands in the 1.5 s after the hog"
        assert run.error(run.states[-1].q) < 1e-3
        status = run.diagnostics["robot_sim"][-1]
        assert status["watchdog_tripped"] == "False", status
        seen = _trips(run.states)
        assert int(status["watchdog_trips"]) == seen, f"{seen} trips seen, /diagnostics says {status['watchdog_trips']}"
        during = [s for s in run.states if started < s.wall < ended]
        periods = np.diff([s.stamp for s in during]) * 1e-9
        print(
            f"CPU hog on both cores for {HOG:.0f} s: converged {converge:.2f} s after the hog started; "
            f"{len(during)} states during it (worst period {float(np.max(periods)) * 1e3:.0f} ms), "
            f"{seen} watchdog trips (counted: {status['watchdog_trips']}); {len(after)} commands in 1.5 s after it"
        )
    finally:
        for hog in hogs:
            if hog.poll() is None:
                hog.kill()
            hog.wait()
        run.close()
