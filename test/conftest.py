"""Test harness: DDS on localhost and a ROS domain of this run's own, rclpy contexts, graphs,
and turns for the tests that must run alone.

The isolation is set at import, before any test starts rclpy or a process, so every node
and every executable a test starts inherits it. Under pytest-xdist each worker is a process
of its own that imports this file, so each worker holds a domain of its own: two workers
never hear each other.

Tests marked `serial` judge real-time behaviour against a bound (a trip within a few
periods, a count of states in a window, a convergence time, a stop after a fault): under
pytest-xdist each runs with no other test beside it, on a machine as quiet as a serial run's.
"""

from __future__ import annotations

import fcntl
import os
import shutil
import sys
import tempfile
from pathlib import Path
from typing import IO

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from graph_tools.isolation import isolate_ros

DOMAIN_ID = isolate_ros()  # sets ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and ROS_DOMAIN_ID

from graph import Graph  # noqa: E402


@pytest.fixture
def graph():
    """An rclpy Context with one EventsExecutor; nodes added to it are spun by `graph.spin_until`."""
    with Graph() as running:
        yield running


#: The run's lock files, made by the xdist controller (or a serial run) in pytest_configure,
#: before it starts the workers, which inherit the variable.
TURNS_VARIABLE = "KC_TEST_TURNS"


def _serial(item: pytest.Item | None) -> bool:
    return item is not None and item.get_closest_marker("serial") is not None


class Turns:
    """A readers-writer lock across the run's workers (flock on two files): every test holds
    `room` shared, a serial test holds it exclusive. `gate` is taken before `room`, and a
    serial test keeps it while it waits, so no test starts after a serial one asked for its
    turn: it waits for the running ones only (flock alone would let it starve). A worker keeps
    its exclusive turn through consecutive serial tests."""

    def __init__(self, directory: Path) -> None:
        self.gate: IO[str] = open(directory / "gate", "w")  # noqa: SIM115 - held for the worker's life
        self.room: IO[str] = open(directory / "room", "w")  # noqa: SIM115
        self.alone = False  # this worker holds the exclusive turn

    def take(self, alone: bool) -> None:
        if alone and self.alone:
            return
        fcntl.flock(self.gate, fcntl.LOCK_EX)
        try:
            fcntl.flock(self.room, fcntl.LOCK_EX if alone else fcntl.LOCK_SH)
        except BaseException:
            fcntl.flock(self.gate, fcntl.LOCK_UN)
            raise
        if alone:
            self.alone = True
        else:
            fcntl.flock(self.gate, fcntl.LOCK_UN)

    def give_back(self) -> None:
        fcntl.flock(self.room, fcntl.LOCK_UN)
        if self.alone:
            self.alone = False
            fcntl.flock(self.gate, fcntl.LOCK_UN)


_turns = pytest.StashKey[Turns]()
_turns_owner = pytest.StashKey[Path]()


def pytest_configure(config: pytest.Config) -> None:
    if TURNS_VARIABLE not in os.environ:  # the xdist controller, or a run without xdist
        os.environ[TURNS_VARIABLE] = tempfile.mkdtemp(prefix="kinematic_control_turns_")
        config.stash[_turns_owner] = Path(os.environ[TURNS_VARIABLE])
    if "PYTEST_XDIST_WORKER" in os.environ:  # only xdist workers run beside one another
        config.stash[_turns] = Turns(Path(os.environ[TURNS_VARIABLE]))


def pytest_unconfigure(config: pytest.Config) -> None:
    if _turns_owner in config.stash:
        shutil.rmtree(config.stash[_turns_owner], ignore_errors=True)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """The serial tests first, in their order: one worker runs them in one exclusive turn at
    the start (pytest-xdist's worksteal gives each worker a contiguous share), not one turn
    each, with every other worker waiting for the tests it runs to end before each."""
    items.sort(key=lambda item: not _serial(item))


@pytest.hookimpl(wrapper=True, tryfirst=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None) -> object:
    """Each test's set-up, call and teardown (module fixtures built or ended with it too) in
    its turn; outside pytest-timeout's, so the wait for a turn is not the test's time."""
    turns = item.config.stash.get(_turns, None)
    if turns is None:
        return (yield)
    turns.take(alone=_serial(item))
    try:
        return (yield)
    finally:
        if not (_serial(item) and _serial(nextitem)):
            turns.give_back()
