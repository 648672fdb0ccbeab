"""Real-time options of a node's process, as MoveIt Servo's `thread_priority`: a SCHED_FIFO
priority for the thread that spins the node, and the CPUs the process may run on.

Both are read-only parameters applied once at start. An option the system refuses (EPERM:
no CAP_SYS_NICE and no RLIMIT_RTPRIO for the priority) is a warning and the node runs on
with the normal scheduler; a value no system could take (a CPU this machine does not have)
is refused like any bad parameter. In node_container they act on every node of the process.
"""

from __future__ import annotations

import contextlib
import errno
import os
from collections.abc import Sequence
from typing import Any

from rclpy.node import Node
from rclpy.parameter import Parameter

from ros_adapters.node_support import ParameterSpec

REALTIME_PARAMETERS = (
    ParameterSpec(
        "thread_priority",
        0,
        "SCHED_FIFO priority (1-99) of the thread that spins the node, as MoveIt Servo's thread_priority; "
        "0: the normal scheduler. Refused by the system (no CAP_SYS_NICE or rtprio limit): a warning.",
        minimum=0,
        maximum=99,
        read_only=True,
    ),
    ParameterSpec(
        "cpu_affinity",
        [],
        "CPU ids every thread of the process runs on (os.sched_setaffinity); empty: all. Refused by the "
        "system: a warning.",
        read_only=True,
        empty_type=Parameter.Type.INTEGER_ARRAY,
    ),
)


def check_realtime_options(values: dict[str, Any]) -> None:
    """ValueError when cpu_affinity names no CPU id this machine has."""
    cpus, count = values["cpu_affinity"], os.cpu_count() or 1
    wrong = [cpu for cpu in cpus if not 0 <= cpu < count]
    if wrong:
        raise ValueError(f"cpu_affinity: {wrong} are not CPU ids of this machine (0-{count - 1})")


def set_process_affinity(cpus: Sequence[int]) -> None:
    """Every thread of this process (rclpy's and the DDS threads too, as `taskset -a` does) on `cpus`."""
    for thread in os.listdir("/proc/self/task"):
        with contextlib.suppress(ProcessLookupError):  # a thread that ended meanwhile
            os.sched_setaffinity(int(thread), cpus)


def apply_realtime_options(node: Node, values: dict[str, Any]) -> None:
    """Apply thread_priority (to the calling thread, the one that will spin) and cpu_affinity.

    What the system refuses is logged as a warning; what was applied at info."""
    logger = node.get_logger()
    cpus = values["cpu_affinity"]
    if cpus:
        try:
            set_process_affinity(cpus)
            logger.info(f"cpu_affinity: the process runs on CPUs {sorted(os.sched_getaffinity(0))}")
        except OSError as error:
            logger.warning(f"cpu_affinity {cpus} not applied: {error.strerror}; running on every CPU")
    priority = values["thread_priority"]
    if priority:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
            logger.info(f"thread_priority: SCHED_FIFO priority {priority}")
        except OSError as error:
            hint = " (needs CAP_SYS_NICE or an rtprio limit: ulimit -r)" if error.errno == errno.EPERM else ""
            logger.warning(f"thread_priority {priority} not applied: {error.strerror}{hint}; normal scheduler")
