"""Start the package's executables as processes, and always stop them."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path


def executable(name: str) -> str:
    """An installed console script of this environment."""
    path = Path(sys.executable).parent / name
    assert path.is_file(), f"{name} is not installed next to {sys.executable}"
    return str(path)


def ros_args(**parameters: object) -> list[str]:
    """--ros-args -p name:=value ..., lists in YAML flow style."""
    arguments = ["--ros-args"]
    for name, value in parameters.items():
        text = str(value).lower() if isinstance(value, bool) else str(value)
        arguments += ["-p", f"{name}:={text}"]
    return arguments


@contextlib.contextmanager
def running(commands: dict[str, list[str]], log_directory: Path) -> Iterator[dict[str, subprocess.Popen]]:
    """Start each command (name: argv) with output to log_directory/name.log; stop all on exit.

    On exit each process gets SIGINT, then SIGKILL after 5 s.
    """
    processes: dict[str, subprocess.Popen] = {}
    try:
        for name, argv in commands.items():
            log = open(log_directory / f"{name}.log", "w")  # noqa: SIM115 - closed with the process
            processes[name] = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, env=dict(os.environ))
            log.close()
        yield processes
    finally:
        for process in processes.values():
            if process.poll() is None:
                process.send_signal(signal.SIGINT)
        for process in processes.values():
            try:
                process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()


def logs(log_directory: Path) -> str:
    return "\n".join(f"--- {path.name}\n{path.read_text()[-3000:]}" for path in sorted(log_directory.glob("*.log")))
