"""Start the package's executables as processes, with their output in log files, and stop them."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import IO

PACKAGE = "kinematic_control"


def find_executable(name: str) -> Path:
    """The package's executable as `ros2 run` finds it (<prefix>/lib/kinematic_control/<name>
    through the ament index), else the console script next to this Python (a venv's bin)."""
    try:
        from ament_index_python.packages import get_package_prefix

        candidate = Path(get_package_prefix(PACKAGE)) / "lib" / PACKAGE / name
        if candidate.is_file() and os.access(candidate, os.X_OK):
            return candidate
    except (ImportError, LookupError, OSError, ValueError):
        pass  # no ament index, or the package is not in it
    candidate = Path(sys.executable).parent / name
    if candidate.is_file() and os.access(candidate, os.X_OK):
        return candidate
    raise FileNotFoundError(f"no executable '{name}' in the ament index nor next to {sys.executable}")


def ros_args(**parameters: object) -> list[str]:
    """--ros-args -p name:=value ...; booleans as true/false, lists in YAML flow style."""
    arguments = ["--ros-args"]
    for name, value in parameters.items():
        text = str(value).lower() if isinstance(value, bool) else str(value)
        arguments += ["-p", f"{name}:={text}"]
    return arguments


class Process:
    """One executable with its output in log_dir/<name>.log."""

    def __init__(self, name: str, arguments: list[str], log_dir: Path) -> None:
        self.name = name
        self.log_path = log_dir / f"{name}.log"
        self._log: IO[bytes] = open(self.log_path, "wb")  # noqa: SIM115 - closed in stop()
        environment = dict(os.environ, PYTHONUNBUFFERED="1", RCUTILS_COLORIZED_OUTPUT="0")
        self.popen = subprocess.Popen(
            [str(find_executable(name)), *arguments],
            stdin=subprocess.DEVNULL,
            stdout=self._log,
            stderr=subprocess.STDOUT,
            env=environment,
        )

    def exited(self) -> int | None:
        return self.popen.poll()

    def tail(self, lines: int = 15) -> str:
        text = self.log_path.read_text(errors="replace").splitlines()[-lines:]
        return "\n".join(f"  {line}" for line in text) or "  (no output)"


def stop(processes: list[Process], wait: float = 3.0) -> list[str]:
    """SIGINT to all, a bounded wait, then SIGKILL; the names of those that had to be killed."""
    for process in processes:
        if process.exited() is None:
            process.popen.send_signal(signal.SIGINT)
    deadline = time.monotonic() + wait
    killed = []
    for process in processes:
        try:
            process.popen.wait(timeout=max(deadline - time.monotonic(), 0.0))
        except subprocess.TimeoutExpired:
            process.popen.kill()
            process.popen.wait()
            killed.append(process.name)
        process._log.close()
    return killed
