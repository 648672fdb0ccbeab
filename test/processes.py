"""Start the package's executables for a test, and always stop them."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path

from graph_tools.processes import Process, find_executable, ros_args, stop

__all__ = ["executable", "logs", "ros_args", "running"]


def executable(name: str) -> str:
    return str(find_executable(name))


@contextlib.contextmanager
def running(commands: dict[str, list[str]], log_directory: Path) -> Iterator[dict[str, Process]]:
    """Start each executable (name: its arguments) with output to log_directory/name.log; stop all on exit."""
    processes: dict[str, Process] = {}
    try:
        for name, arguments in commands.items():
            processes[name] = Process(name, arguments, log_directory)
        yield processes
    finally:
        stop(list(processes.values()), wait=5.0)


def logs(log_directory: Path) -> str:
    return "\n".join(f"--- {path.name}\n{path.read_text()[-3000:]}" for path in sorted(log_directory.glob("*.log")))
