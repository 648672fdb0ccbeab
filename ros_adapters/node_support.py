"""What every node of the package shares: declared parameters, the robot model from
parameters, diagnostics, and main().

Parameters are declared from a list of `ParameterSpec` with a ParameterDescriptor
(description, type, range, read-only), checked when set: the node's `configure` callback
builds everything the new values imply in locals and swaps it in only when every part is
accepted, and only then are the values taken, so a bad value is refused with a reason and
nothing is half-applied. An accepted live change is logged at info (`name: old -> new`).

`InternalErrors` is how a node tells a bug from bad input: an exception its input did not
cause is logged with its traceback (throttled), counted, and reported until a cycle passes.
"""

from __future__ import annotations

import sys
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy._rclpy_pybind11 import RCLError
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message

from control_core.model.robot_model import RobotModel, RobotModelError
from ros_adapters.node_logging import RefusalWarnings
from ros_adapters.spinning import spin_nodes

if TYPE_CHECKING:
    from ros_adapters.schema import NodeSchema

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

    @property
    def type(self) -> Parameter.Type:
        """The parameter's type: the default's, or `empty_type` for an empty list."""
        return self.empty_type if self.default == [] else Parameter.Type.from_parameter_value(self.default)

    def signature(self) -> str:
        """name (type, default, range or choices, read-only), as --help shows it."""
        facts = [TYPE_NAMES[self.type], f"default {format_value(self.default)}"]
        if self.minimum is not None or self.maximum is not None:
            low = "-inf" if self.minimum is None else format_value(self.minimum)
            high = "inf" if self.maximum is None else format_value(self.maximum)
            facts.append(f"range [{low}, {high}]")
        if self.choices:
            facts.append(f"one of {', '.join(self.choices)}")
        if self.read_only:
            facts.append("read-only")
        return f"{self.name} ({'; '.join(facts)})"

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


TYPE_NAMES = {
    Parameter.Type.BOOL: "bool",
    Parameter.Type.INTEGER: "integer",
    Parameter.Type.DOUBLE: "double",
    Parameter.Type.STRING: "string",
    Parameter.Type.BOOL_ARRAY: "bool[]",
    Parameter.Type.INTEGER_ARRAY: "integer[]",
    Parameter.Type.DOUBLE_ARRAY: "double[]",
    Parameter.Type.STRING_ARRAY: "string[]",
}


def format_value(value: Any) -> str:
    """A parameter value as it is typed after `-p name:=` (true, 0.01, [a, b]; "" for an empty string)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(format_value(item) for item in value) + "]"
    if value == "":
        return '""'
    return str(value)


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
    a full set of parameter values, raising ValueError with a reason to refuse them. It is
    all-or-nothing: it builds every part in locals first and assigns to the node only after
    the last part is accepted, so a refused set leaves every object as it was.
    """

    def __init__(self, name: str, specs: Sequence[ParameterSpec], **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.refusal_warnings = RefusalWarnings(self.get_logger())  # each reason once, a repeat every 10 s
        self.rejected: dict[str, int] = {}  # refused messages per input (refuse_input)
        self.last_rejection = ""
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

    def refuse_input(self, topic: str, reason: str) -> None:
        """A message on `topic` refused for `reason`: counted in `rejected`, kept as the last
        rejection for /diagnostics, and logged as RefusalWarnings allows."""
        self.rejected[topic] = self.rejected.get(topic, 0) + 1
        self.last_rejection = f"{topic}: {reason}"
        self.refusal_warnings.warning(f"{topic} refused: {reason}")

    def _declare(self, specs: Sequence[ParameterSpec]) -> None:
        """Declare each spec's parameter with a value: the override given, else the default."""
        for spec in specs:
            self._specs[spec.name] = spec
            if spec.default == []:
                self._declare_empty_list(spec)
            else:
                self.declare_parameter(spec.name, spec.default, spec.descriptor())
            self.parameter_values[spec.name] = _value_or_default(self.get_parameter(spec.name).value, spec.default)

    def _declare_empty_list(self, spec: ParameterSpec) -> None:
        """Declare an array parameter whose default is empty with the empty list of its type as value.

        rclpy 7.1.6's declare_parameter cannot: it takes [] for a byte array, and a parameter
        declared with its type alone has no value, for which the get_parameters service answers
        nothing at all (`ros2 param dump` prints `{}`, `ros2 param get` "Parameter not set").
        So this takes the declaration's own last step with the typed value. An empty list in a
        params file (what `ros2 param dump` writes) or `-p name:=[]` arrives as an override
        with no value, and an empty Python list as a byte array: both are the empty list too.
        """
        override = self._parameter_overrides.get(spec.name)
        if override is None or not override.value:  # none, no value, or an empty list of any type
            parameter = Parameter(spec.name, spec.type, [])
        else:  # a value of another type is refused by the declaration, as declare_parameter does
            parameter = Parameter(spec.name, value=override.value)
        descriptor = spec.descriptor()
        descriptor.type = spec.type.value
        self._declare_parameter_common([parameter], {spec.name: descriptor})

    def more_parameters(self, values: dict[str, Any]) -> Sequence[ParameterSpec]:
        """Parameters to declare after the fixed ones, from their values (none by default)."""
        return ()

    def configure(self, values: dict[str, Any]) -> None:
        """Build the node's objects from `values` (all of them, then assign); raise ValueError to refuse."""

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
        except Exception as error:  # a bug in configure: refuse the set, keep the node running
            self.get_logger().error(f"internal error while configuring: {traceback.format_exc()}")
            return SetParametersResult(successful=False, reason=f"internal error: {type(error).__name__}: {error}")
        changes = [
            f"{name}: {self.parameter_values[name]!r} -> {value!r}"
            for name, value in candidate.items()
            if value != self.parameter_values[name]
        ]
        self.parameter_values = candidate
        for change in changes:
            self.get_logger().info(change)
        return SetParametersResult(successful=True)


def wire_bytes(message: Any) -> bytes:
    """What a raw subscription hands its callback: its bytes as they are, a message object
    (a test's, or a user's code calling the callback) serialized, so both take one path."""
    return message if isinstance(message, bytes) else serialize_message(message)


class InternalErrors:
    """The exceptions of a node's callbacks that its input did not cause: bugs.

    Call `record(where)` inside the `except` block: the traceback is logged at error level
    (at most once a second), `count` grows, and `failing` holds until `cleared()` after the
    next cycle that worked. Diagnostics report `count`, `last` and ERROR while `failing`.
    """

    def __init__(self, node: Node) -> None:
        self._logger = node.get_logger()
        self.count = 0
        self.failing = False
        self.last = ""

    def record(self, where: str) -> None:
        error = sys.exc_info()[1]
        self.count += 1
        self.failing = True
        self.last = f"{where}: {type(error).__name__}: {error}"
        self._logger.error(
            f"internal error in {where} (a bug, not the input), #{self.count}:\n{traceback.format_exc()}",
            throttle_duration_sec=1.0,
        )

    def cleared(self) -> None:
        self.failing = False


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


def load_yaml_file(path: Path, what: str) -> Any:
    """The content of the YAML file `path`; ValueError naming `what` and the line when it cannot be read."""
    try:
        return yaml.safe_load(path.read_text())
    except OSError as error:
        raise ValueError(f"cannot read {what} {path}: {error.strerror}") from error
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(error, "problem", None) or error
        raise ValueError(f"{what} {path} is not valid YAML{where}: {problem}") from error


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
            content = load_yaml_file(path, "the parameters file")
        except ValueError as error:
            return str(error)
        if not isinstance(content, dict):
            return f"the parameters file {path} is not a mapping of node names to ros__parameters"
    return None


def help_requested(argv: Sequence[str]) -> bool:
    """True when the user's own arguments (after argv[0], the program, and before --ros-args) hold -h or --help."""
    arguments = list(argv[1:])
    if "--ros-args" in arguments:
        arguments = arguments[: arguments.index("--ros-args")]
    return any(argument in ("-h", "--help") for argument in arguments)


#: rcl's words for a `-p name:=value` it could not read, and why that happens to long text.
_OVERRIDE_RULE_REFUSED = "Couldn't parse parameter override rule"
_OVERRIDE_RULE_HINT = (
    " (rcl reads a -p value as YAML, so ': ' or ' #' in text such as a URDF breaks or cuts it: pass the file"
    " with robot_description_file:=<path>, or the text in a --params-file)"
)


def rcl_reason(error: RCLError) -> str:
    """rcl's reason for an error in one line: without its source locations (", at /path/file.c:123"), a
    multi-line argument it quotes (an inline URDF) cut at its first line, and for an unreadable `-p` rule
    the reason and the way around it."""
    reason = str(error).split(", at /")[0]
    first, *rest = reason.splitlines() or [""]
    reason = f"{first} ...'" if rest else first
    return reason + _OVERRIDE_RULE_HINT if _OVERRIDE_RULE_REFUSED in reason else reason


def init_rclpy(args: Sequence[str] | None) -> bool:
    """rclpy.init(args); False, with rcl's reason printed in one line, for malformed ROS arguments."""
    try:
        rclpy.init(args=args)
    except RCLError as error:
        print(f"error: {rcl_reason(error)}", file=sys.stderr)
        return False
    return True


def run_node(node_factory: Callable[[], Node], args: list[str] | None = None, schema: NodeSchema | None = None) -> int:
    """init, build the node, spin it on an EventsExecutor until shutdown, clean up.

    `args` is the whole command line, program first (sys.argv when None). With -h or --help
    it prints the schema's help and returns 0, with no rclpy init and no node.
    A node that cannot start (bad parameters, unknown robot) prints the reason and
    returns 2, with no traceback. A node that ends by itself sets `finished` (its last
    messages get half a second to reach reliable subscribers); one whose work can break
    for good names the exceptions in `fatal_errors`: they are printed in one line, exit 2.
    """
    argv = sys.argv if args is None else args
    if schema is not None and help_requested(argv):
        print(schema.help_text())
        return 0
    problem = params_file_problem(argv)
    if problem:
        print(f"error: {problem}", file=sys.stderr)
        return 2
    if not init_rclpy(args):
        return 2
    try:
        node = node_factory()
    except (ValueError, ParameterException) as error:
        print(f"error: {error}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        # Ctrl-C while the node is still starting (it may publish before its constructor
        # returns): a shutdown like one during the spin, not a crash.
        rclpy.try_shutdown()
        return 0
    return spin_nodes([node])
