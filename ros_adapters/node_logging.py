"""What a node logs besides its own transitions: accepted parameter changes, and refused
input once per reason.

Each refused input is counted in /diagnostics; the log is for the reader of a terminal, so
it says each new reason once (a warning) and a reason that keeps coming back at most every
`repeat_period` seconds, with how many times it came since; a flood of distinct reasons
(a fuzzer's) gives at most `burst` lines a second.
"""

from __future__ import annotations

import time
from collections import OrderedDict, deque
from typing import Any

from rclpy.node import Node
from rclpy.parameter import Parameter


def log_parameter_changes(node: Node) -> None:
    """Log every accepted parameter change at info, `name: old -> new`.

    Registered after the node's parameters are declared, so only later sets are logged
    (rclpy calls post-set callbacks only for values it has accepted).
    """
    values = {name: parameter.value for name, parameter in node.get_parameters_by_prefix("").items()}

    def changed(parameters: list[Parameter]) -> None:
        for parameter in parameters:
            old = values.get(parameter.name)
            if old != parameter.value:
                node.get_logger().info(f"parameter {parameter.name}: {_shown(old)} -> {_shown(parameter.value)}")
            values[parameter.name] = parameter.value

    node.add_post_set_parameters_callback(changed)


def _shown(value: Any) -> str:
    """A parameter value as the command line writes it (arrays as lists)."""
    if value is None or isinstance(value, (str, bool, int, float)):
        return repr(value)
    return repr(list(value))


class RefusalLog:
    """Which refusals to log: each new reason once, a repeated one every `repeat_period` [s].

    Args:
        repeat_period: the least wall time between two lines for the same reason [s].
        remembered: how many distinct reasons are remembered (the oldest are forgotten, so
            a flood of distinct reasons cannot grow memory).
        burst: at most this many lines in any second; a new reason beyond it is not
            remembered, so it is logged when it comes again.
    """

    def __init__(self, repeat_period: float = 10.0, remembered: int = 64, burst: int = 10) -> None:
        self.repeat_period = repeat_period
        self.remembered = remembered
        self._recent: deque[float] = deque(maxlen=burst)  # wall times of the last lines
        # reason -> (wall time of its last line, times refused since that line)
        self._reasons: OrderedDict[str, tuple[float, int]] = OrderedDict()

    def line(self, reason: str, now: float | None = None) -> str | None:
        """The line to log for one more refusal for `reason`, or None to stay quiet."""
        now = time.monotonic() if now is None else now
        seen = self._reasons.get(reason)
        if seen is None:
            if not self._room(now):
                return None
            self._reasons[reason] = (now, 0)
            if len(self._reasons) > self.remembered:
                self._reasons.popitem(last=False)
            return reason
        logged_at, since = seen
        self._reasons.move_to_end(reason)
        if now - logged_at >= self.repeat_period and self._room(now):
            self._reasons[reason] = (now, 0)
            return f"{reason} (again, {since + 1} times in {now - logged_at:.0f} s)"
        self._reasons[reason] = (logged_at, since + 1)
        return None

    def __len__(self) -> int:
        """How many distinct reasons are remembered."""
        return len(self._reasons)

    def _room(self, now: float) -> bool:
        """Whether one more line fits in the last second's burst; if so, it is counted."""
        recent = self._recent
        if len(recent) == recent.maxlen and now - recent[0] < 1.0:
            return False
        recent.append(now)
        return True


class RefusalWarnings:
    """Logs refused input as warnings, as few as RefusalLog says, deciding before rclpy's logger
    is called: rclpy 7.1.6's logger looks up its caller's source file (inspect, ~4 ms here) on
    every call, throttled or not, so a flood of bad input through `throttle_duration_sec`
    would cost the node 4 ms a message and starve its cycle."""

    def __init__(self, logger: Any, log: RefusalLog | None = None) -> None:
        self._logger = logger
        self._log = RefusalLog() if log is None else log

    def warning(self, reason: str) -> None:
        line = self._log.line(reason)
        if line is not None:
            self._logger.warning(line)
