"""What an executable is, in one place: its parameters, the topics it reads and writes, its --help.

Each executable's schema module (robot_sim/parameters.py, kinematic_controller/parameters.py,
...) holds its `ParameterSpec` table and a `NodeSchema`. The node declares the same specs,
`run_node` answers `--help` from the schema without initializing rclpy, and a test checks the
README's parameter tables against the schemas.
"""

from __future__ import annotations

import textwrap
from dataclasses import dataclass

from ros_adapters.node_support import ParameterSpec


@dataclass(frozen=True)
class Topic:
    """A topic an executable reads or writes: name (relative unless it starts with /), type, what it carries."""

    name: str
    type: str
    meaning: str


@dataclass(frozen=True)
class NodeSchema:
    """An executable's parameters and topics.

    Attributes:
        executable: the console script's name, also the node's name.
        summary: what it does, one or two sentences.
        parameters: every parameter it declares at start-up, in declaration order.
        dynamic_parameters: parameters declared from others' values, with a placeholder in the
            name (`<task>.gain`, one set per entry of `tasks`).
        dynamic_note: which values declare them (the heading of their list in --help).
        subscribes, publishes: the topics it reads and writes.
        usage: the command-line forms, after the executable's name.
    """

    executable: str
    summary: str
    parameters: tuple[ParameterSpec, ...]
    subscribes: tuple[Topic, ...] = ()
    publishes: tuple[Topic, ...] = ()
    dynamic_parameters: tuple[ParameterSpec, ...] = ()
    dynamic_note: str = ""
    usage: str = "[-h] [--ros-args [-p NAME:=VALUE ...] [--params-file FILE]]"

    @property
    def all_parameters(self) -> tuple[ParameterSpec, ...]:
        return self.parameters + self.dynamic_parameters

    def help_text(self, width: int = 100) -> str:
        """The usage, the summary, the topics and every parameter with type, default, range and meaning."""
        lines = [f"usage: {self.executable} {self.usage}", "", *textwrap.wrap(self.summary, width)]
        for heading, topics in (("reads", self.subscribes), ("writes", self.publishes)):
            if topics:
                lines += ["", f"topics it {heading}:"]
                lines += [_entry(f"{topic.name} ({topic.type})", topic.meaning, width) for topic in topics]
        lines += ["", "parameters (--ros-args -p NAME:=VALUE, or a --params-file):"]
        lines += [_entry(spec.signature(), spec.description, width) for spec in self.parameters]
        if self.dynamic_parameters:
            lines += ["", f"{self.dynamic_note}:"]
            lines += [_entry(spec.signature(), spec.description, width) for spec in self.dynamic_parameters]
        return "\n".join(lines)


def _entry(title: str, text: str, width: int) -> str:
    body = textwrap.fill(text, width, initial_indent="      ", subsequent_indent="      ")
    return f"  {title}\n{body}"
