"""The `ros2 bag` forms of bag_record's and bag_play's command lines, as `--ros-args -p` parameters.

Users type `bag_record -o run -s mcap joint_states /tf` or `bag_play run -r 2 -l --clock` from
habit; each such option means what it means to `ros2 bag record` / `ros2 bag play` (Jazzy)
and becomes the node's parameter, appended to the command line as one more `--ros-args`
section, so `--ros-args` keeps working beside it. The options are read from the arguments
before the first `--ros-args`; a parameter given both ways (`-o a --ros-args -p output:=b`)
is a clash, refused with one line. `-h` / `--help` pass through untouched (run_node answers
them).
"""

from __future__ import annotations

import argparse
import itertools
import sys
from collections.abc import Callable, Sequence
from typing import Any

from rclpy.node import Node

from ros_adapters.node_support import run_node
from ros_adapters.schema import NodeSchema

ROS_ARGS = "--ros-args"
HELP = ("-h", "--help")


class CommandLineError(Exception):
    """A command line refused; the text is the one-line reason."""


class _Parser(argparse.ArgumentParser):
    """argparse that raises CommandLineError instead of printing its usage and exiting."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise CommandLineError(message)


def parser(prog: str) -> argparse.ArgumentParser:
    """An argument parser for the ros2-bag forms (no -h of its own: that passes through)."""
    return _Parser(prog=prog, add_help=False, allow_abbrev=False)


def yaml_value(value: Any) -> str:
    """value as a `-p name:=value` right-hand side (YAML): strings quoted, so '1' or 'true'
    stay strings; floats with a point, so they stay doubles; lists in flow style."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(yaml_value(item) for item in value) + "]"
    text = str(value).replace("'", "''")
    return f"'{text}'"


def parameters_set_in(ros_arguments: Sequence[str]) -> dict[str, str]:
    """The parameters `-p` / `--param` set in the --ros-args sections: name -> the argument."""
    found = {}
    for flag, argument in itertools.pairwise(ros_arguments):
        if flag in ("-p", "--param") and ":=" in argument:
            name = argument.split(":=", 1)[0].rsplit(":", 1)[-1]  # 'node:name:=v' sets name too
            found[name] = argument
    return found


def with_ros2_bag_forms(
    argv: Sequence[str],
    prog: str,
    build: Callable[[argparse.ArgumentParser], None],
    to_parameters: Callable[[argparse.Namespace], dict[str, Any]],
) -> list[str]:
    """argv (argv[0] the program, as rclpy.init takes it) with the ros2-bag options before the
    first --ros-args turned into one more --ros-args section of `-p name:=value`.

    Args:
        build: adds the tool's options to the parser.
        to_parameters: the parsed options -> parameter values (only those given).

    Raises:
        CommandLineError: an unknown option, a bad value, or a parameter given both ways.
    """
    argv = list(argv)
    program, arguments = argv[:1], argv[1:]
    split = arguments.index(ROS_ARGS) if ROS_ARGS in arguments else len(arguments)
    ours, ros_arguments = arguments[:split], arguments[split:]
    if not ours or any(argument in HELP for argument in ours):
        return argv
    options = parser(prog)
    build(options)
    parameters = to_parameters(options.parse_args(ours))
    already = parameters_set_in(ros_arguments)
    for name in parameters:
        if name in already:
            raise CommandLineError(
                f"{name} is given twice: by the ros2 bag options and by --ros-args -p {already[name]}"
            )
    section = [ROS_ARGS]
    for name, value in parameters.items():
        section += ["-p", f"{name}:={yaml_value(value)}"]
    return [*program, *ros_arguments, *section]


def run_with_ros2_bag_forms(
    node_factory: Callable[[], Node],
    args: list[str] | None,
    schema: NodeSchema,
    build: Callable[[argparse.ArgumentParser], None],
    to_parameters: Callable[[argparse.Namespace], dict[str, Any]],
) -> int:
    """main() of a bag tool: its ros2-bag forms turned into parameters, then run_node; a refused
    command line is one line on stderr and exit 2.

    args: the command line with the program first (rclpy.init's form); default sys.argv.
    """
    argv = sys.argv if args is None else args
    try:
        argv = with_ros2_bag_forms(argv, schema.executable, build, to_parameters)
    except CommandLineError as error:
        print(f"{schema.executable}: error: {error}", file=sys.stderr)
        return 2
    return run_node(node_factory, argv, schema)
