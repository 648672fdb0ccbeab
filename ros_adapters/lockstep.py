"""Lockstep's repeated answer: a command sent again, marked with the time of the state it answers.

In lockstep robot_sim takes one command per state and steps; while none comes it repeats its
state t_k every `lockstep_resend_period` of wall time. A controller that hears again a state
it has answered knows the sim has not taken that answer: it was lost, refused, or is still on
its way. It sends the same values again, with one layout dimension labelled
`state_ns=<t_k in ns>` (size and stride n: the labelled layout of
ros_adapters.messages.float_array). The sim takes a marked command only while its time is
t_k: if the first answer was merely late, the sim has stepped on it and is at t_{k+1} when the
repeat comes, so it ignores the repeat and never steps twice on one state's answer. Every
other command, plain (ros2_control's empty layout) or not, is taken as before, and a reader
that ignores the layout (forward_command_controller) sees the same values.

Commands from one publisher arrive in the order they were sent, and a controller sends the
repeat only after the first answer, so the first answer never arrives after its repeat.

Every lockstep client (kinematic_controller, joint_trajectory_controller, lqr_controller) sends
its commands through a CommandPublisher, which keeps the last answer and sends it again.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ros_adapters.codecs import (
    CodecError,
    Float64MultiArrayEncoder,
    Float64MultiArrayPublisher,
    decode_float64_multi_array,
)
from ros_adapters.codecs.cdr import PAYLOAD_START

STATE_LABEL = "state_ns="
_NO_DIMENSIONS = bytes(4)  # layout.dim's count, 0, as the first field after the encapsulation


def repeated_answer(values: np.ndarray, state_ns: int) -> bytes:
    """The Float64MultiArray bytes of `values` marked as the answer to the state at `state_ns` [ns]."""
    return Float64MultiArrayEncoder.labelled(f"{STATE_LABEL}{state_ns}", len(values)).encode(values)


def answered_state_ns(data: bytes) -> int | None:
    """The state time [ns] a repeated answer's bytes are marked with; None for any other command
    (a plain one, other layouts, and bytes that do not decode, which the command decoder refuses)."""
    if data[PAYLOAD_START : PAYLOAD_START + len(_NO_DIMENSIONS)] == _NO_DIMENSIONS:
        return None  # the plain command of every cycle: one slice compare
    try:
        dims = decode_float64_multi_array(data).dims
    except CodecError:
        return None
    if len(dims) != 1 or not dims[0].label.startswith(STATE_LABEL):
        return None
    try:
        return int(dims[0].label[len(STATE_LABEL) :])
    except ValueError:
        return None


class CommandPublisher(Float64MultiArrayPublisher):
    """A controller's command topic: each state's command (plain), and, when the sim repeats the
    state answered last, that command again marked with the state's time (`repeated_answer`).

    `answered_ns` is the state [ns] answered last (None before the first), `repeated_answers`
    how many repeats went out (the controllers' /diagnostics key of that name).
    """

    def __init__(self, publisher: Any) -> None:
        super().__init__(publisher)
        self.answered_ns: int | None = None
        self.repeated_answers = 0
        self._answer: np.ndarray | None = None

    def answer(self, state_ns: int, command: np.ndarray) -> None:
        """Publish the command for the state at `state_ns` [ns] and keep it for a repeat."""
        self.answered_ns, self._answer = state_ns, command
        self.publish(command)

    def answer_again(self, state_ns: int) -> bool:
        """If `state_ns` is the state answered last, send its command again, marked, and say True:
        the sim has not taken the answer, and the state is not a new cycle."""
        if state_ns != self.answered_ns:
            return False
        self.repeated_answers += 1
        self.publisher.publish(repeated_answer(self._answer, state_ns))
        return True
