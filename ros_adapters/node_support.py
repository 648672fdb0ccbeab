"""What every node of the package shares: declared parameters, the robot model from
parameters, diagnostics, and main().

Parameters are declared from a list of `ParameterSpec` with a ParameterDescriptor
(description, type, range, read-only), checked when set: the node's `configure` callback
builds everything the new values imply, and only if that succeeds are the values taken,
so a bad value is refused with a reason and nothing is half-applied.
"""

from __future__ import annotations

import gc
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy._rclpy_pybind11 import RCLError
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from control_core.model.robot_model import RobotModel, RobotModelError

OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR
INT64_MIN, INT64_MAX = -(2**63), 2**63 - 1


@dataclass(frozen=True)
class ParameterSpec:
    """A parameter: name, default (its type is the parameter's type), what it means.

    Attributes:
        choices: the allowed strings, for a string parameter.
        minimum, maximum: the allowed closed range, for a float or an integer parameter.
        read_only: set at start-up only (from YAML or the command line).
    """

    name: str
    default: Any
    description: str
    choices: tuple[str, ...] = ()
    minimum: float | None = None
    maximum: float | None = None
    read_only: bool = False
    #: The element type of an array parameter whose default is empty.
    empty_type: Parameter.Type = Parameter.Type.DOUBLE_ARRAY

    def descriptor(self) -> ParameterDescriptor:
        description = self.description
        if self.choices:
            description += f" One of: {', '.join(self.choices)}."
        descriptor = ParameterDescriptor(description=description, read_only=self.read_only)
        if isinstance(self.default, int) and not isinstance(self.default, bool):
            if self.minimum is not None or self.maximum is not None:
                descriptor.integer_range = [
                    IntegerRange(
                        from_value=INT64_MIN if self.minimum is None else int(self.minimum),
                        to_value=INT64_MAX if self.maximum is None else int(self.maximum),
                        step=1,
                    )
                ]
        elif self.minimum is not None or self.maximum is not None:
            descriptor.floating_point_range = [
                FloatingPointRange(
                    from_value=-sys.float_info.max if self.minimum is None else self.minimum,
                    to_value=sys.float_info.max if self.maximum is None else self.maximum,
                )
            ]
        return descriptor

    def check(self, value: Any) -> str | None:
        """The reason `value` is refused, or None."""
        if self.choices and value not in self.choices:
            return f"{self.name} must be one of {', '.join(self.choices)}, got '{value}'"
        if isinstance(value, float) and value != value:
            return f"{self.name} must not be NaN"
        return None


ROBOT_PARAMETERS = (
    ParameterSpec("robot", "kuka_kr5", "A shipped robot by name (config/robots/<name>.urdf).", read_only=True),
    ParameterSpec("robot_description_file", "", "Path of a URDF file; overrides 'robot'.", read_only=True),
    ParameterSpec(
        "robot_description", "", "URDF text; overrides 'robot' and 'robot_description_file'.", read_only=True
    ),
)


class ConfiguredNode(Node):
    """A Node whose parameters come from specs and are applied through `configure`.

    Subclasses implement `configure(values)`, which builds the node's working objects from
    a full set of parameter values, raising ValueError with a reason to refuse them.
    """

    def __init__(self, name: str, specs: Sequence[ParameterSpec], **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.refusal_warnings = ThrottledWarnings(self.get_logger())  # one line a second per key
        self._specs: dict[str, ParameterSpec] = {}  # filled by _declare
        self.parameter_values: dict[str, Any] = {}
        self._declare(specs)
        # Parameters whose names depend on others' values (a task list's per-task settings).
        self._declare(self.more_parameters(dict(self.parameter_values)))
        reasons = [r for name, v in self.parameter_values.items() if (r := self._specs[name].check(v))]
        if reasons:
            raise ValueError("; ".join(reasons))
        self.configure(dict(self.parameter_values))
        self.add_on_set_parameters_callback(self._on_set_parameters)

    def _declare(self, specs: Sequence[ParameterSpec]) -> None:
        for spec in specs:
            self._specs[spec.name] = spec
            # An empty list says nothing of its element type: float arrays unless said otherwise.
            default = spec.empty_type if spec.default == [] else spec.default
            self.declare_parameter(spec.name, default, spec.descriptor())
            self.parameter_values[spec.name] = _value_or_default(self.get_parameter_or(spec.name).value, spec.default)

    def more_parameters(self, values: dict[str, Any]) -> Sequence[ParameterSpec]:
        """Parameters to declare after the fixed ones, from their values (none by default)."""
        return ()

    def configure(self, values: dict[str, Any]) -> None:
        """Build the node's objects from `values`; raise ValueError to refuse them."""

    def _on_set_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        candidate = dict(self.parameter_values)
        for parameter in parameters:
            spec = self._specs.get(parameter.name)
            if spec is None:
                continue
            reason = spec.check(parameter.value)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
            candidate[parameter.name] = _value_or_default(parameter.value, spec.default)
        try:
            self.configure(candidate)
        except ValueError as error:
            return SetParametersResult(successful=False, reason=str(error))
        self.parameter_values = candidate
        return SetParametersResult(successful=True)


def _value_or_default(value: Any, default: Any) -> Any:
    """A declared-but-unset parameter reads as None; use its default then. Arrays as lists."""
    if value is None:
        return default
    return list(value) if not isinstance(value, (str, bool, int, float)) else value


def load_robot(values: dict[str, Any]) -> RobotModel:
    """The robot model the parameters name: robot_description, else the file, else `robot`."""
    try:
        if values["robot_description"]:
            return RobotModel(values["robot_description"])
        if values["robot_description_file"]:
            return RobotModel.from_file(values["robot_description_file"])
        return RobotModel.shipped(values["robot"])
    except RobotModelError as error:
        raise ValueError(str(error)) from error


class Diagnostics:
    """Publishes one DiagnosticStatus of a node on /diagnostics, once a second (wall time).

    Args:
        node: the publishing node; the status is named after it.
        report: returns (level, message, values) when called.
    """

    def __init__(self, node: Node, report: Callable[[], tuple[int, str, dict[str, Any]]], period: float = 1.0) -> None:
        self._node = node
        self._report = report
        self._publisher = node.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self._timer = node.create_timer(period, self.publish, clock=rclpy.clock.Clock())

    def status(self) -> DiagnosticStatus:
        level, message, values = self._report()
        return DiagnosticStatus(
            level=level,
            name=f"{self._node.get_name()}",
            message=message,
            hardware_id=self._node.get_fully_qualified_name(),
            values=[KeyValue(key=key, value=str(value)) for key, value in values.items()],
        )

    def publish(self) -> None:
        array = DiagnosticArray(status=[self.status()])
        array.header.stamp = self._node.get_clock().now().to_msg()
        self._publisher.publish(array)


def params_file_problem(args: Sequence[str]) -> str | None:
    """Why a `--params-file` among the ROS arguments cannot be used, or None: checked before
    rclpy.init, which fails on it with a traceback (and rcl's parser names no line)."""
    arguments = list(args)
    if "--ros-args" not in arguments:
        return None
    for index in range(arguments.index("--ros-args") + 1, len(arguments)):
        if arguments[index] != "--params-file":
            continue
        if index + 1 == len(arguments):
            return "--params-file needs the name of a parameters file"
        path = Path(arguments[index + 1])
        try:
            content = yaml.safe_load(path.read_text())
        except OSError as error:
            return f"cannot read the parameters file {path}: {error.strerror}"
        except yaml.YAMLError as error:
            mark = getattr(error, "problem_mark", None)
            where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
            return f"the parameters file {path} is not valid YAML{where}: {getattr(error, 'problem', None) or error}"
        if not isinstance(content, dict):
            return f"the parameters file {path} is not a mapping of node names to ros__parameters"
    return None


def run_node(node_factory: Callable[[], Node], args: list[str] | None = None) -> int:
    """init, build the node, spin it on an EventsExecutor until shutdown, clean up.

    A node that cannot start (bad parameters, unknown robot) prints the reason and
    returns 2, with no traceback. A node that ends by itself sets `finished` (its last
    messages get half a second to reach reliable subscribers); one whose work can break
    for good names the exceptions in `fatal_errors`: they are printed in one line, exit 2.
    """
    problem = params_file_problem(sys.argv if args is None else args)
    if problem:
        print(f"error: {problem}", file=sys.stderr)
        return 2
    try:
        rclpy.init(args=args)
    except RCLError as error:  # malformed ROS arguments: rcl's reason, without its source locations
        print(f"error: {str(error).split(', at /')[0]}", file=sys.stderr)
        return 2
    try:
        node = node_factory()
    except (ValueError, ParameterException) as error:
        print(f"error: {error}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    executor = EventsExecutor()
    executor.add_node(node)
    gc.freeze()  # the start-up objects are long-lived; keep the collector off them
    code = 0
    try:
        # EventsExecutor.spin() with no timeout never wakes in this rclpy (7.1.6), not even
        # for timers or SIGINT; spin_once with a finite timeout does.
        while rclpy.ok() and not getattr(node, "finished", False):
            executor.spin_once(timeout_sec=0.1)
        linger = time.monotonic() + 0.5
        while rclpy.ok() and time.monotonic() < linger:
            executor.spin_once(timeout_sec=0.05)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except getattr(node, "fatal_errors", ()) as error:
        print(f"error: {error}", file=sys.stderr)
        code = 2
    except Exception:
        # A callback that was publishing when a signal shut the context down fails on the
        # dead context (RCLError, or pybind11's RuntimeError); that is the shutdown, not a fault.
        if rclpy.ok():
            raise
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return code


class ThrottledWarnings:
    """Warnings logged at most once per `period` wall seconds per key (a topic, an interface).

    Decided here, before rclpy's logger is called: rclpy 7.1.6's logger looks up its caller's
    source file (inspect, ~4 ms here) on every call, throttled or not, so a flood of bad input
    through `throttle_duration_sec` would cost the node 4 ms a message and starve its cycle.
    """

    def __init__(self, logger: Any, period: float = 1.0) -> None:
        self._logger = logger
        self._period = period
        self._last: dict[str, float] = {}

    def warning(self, key: str, text: str) -> None:
        now = time.monotonic()
        if now - self._last.get(key, -float("inf")) >= self._period:
            self._last[key] = now
            self._logger.warning(text)
