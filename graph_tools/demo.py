"""Example 1 of the notes through the whole node graph: the KR5 reaches a pose offset from its start.

    python -m graph_tools.demo --output results/example1

Starts robot_sim (realtime), kinematic_controller and constant_pose_publisher as separate
processes (their output goes to <output>/<name>.log), records the graph into <output>/bag
with an in-process BagRecorder, prints the task error as it falls, and stops when every
|r_i| < 1e-3 (exit 0) or after --timeout seconds (exit 1). Then it writes
<output>/example1.png with plot_run and prints the run's summary, and <output>/example1.html
with bag_view (the run in 3D, self-contained: open it in a browser).
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import sys
import time
from pathlib import Path

import numpy as np

from control_core.metrics import TOLERANCE
from graph_tools.examples import EXAMPLES
from graph_tools.isolation import isolate_ros
from graph_tools.plots.figures import figure_paths
from graph_tools.processes import Process, ros_args, stop

PRINT_PERIOD = 0.25  # seconds of run time between two printed lines
TAIL_AFTER_CONVERGENCE = 0.5  # seconds recorded after convergence, so the figure shows it settled
STOP_WAIT = 3.0  # seconds a process has to exit after SIGINT before it is killed

EXAMPLE = EXAMPLES["example1_linear"]
PROCESSES = {
    "robot_sim": ros_args(mode="realtime", **EXAMPLE.sim),
    "kinematic_controller": ros_args(**EXAMPLE.controller),
    EXAMPLE.publisher: ros_args(**EXAMPLE.publisher_parameters),
}
#: What the demo writes into its output directory; only such a directory is removed.
OUTPUTS = {
    "bag",
    *(path.name for path in figure_paths("example1.png").values()),
    "example1.html",
    *(f"{name}.log" for name in PROCESSES),
}


class DemoError(Exception):
    """The demo cannot run or did not succeed; the text says why."""


def prepare_output(output: Path) -> None:
    """An empty output directory; a previous demo's is removed, anything else is refused."""
    if output.exists():
        if not output.is_dir():
            raise DemoError(f"{output} exists and is not a directory")
        foreign = sorted(entry.name for entry in output.iterdir() if entry.name not in OUTPUTS)
        if foreign:
            raise DemoError(f"{output} holds files the demo did not write ({', '.join(foreign[:5])}); not removing it")
        shutil.rmtree(output)
    output.mkdir(parents=True)


class Monitor:
    """Prints the task error as it falls and notes when every |r_i| is below the tolerance."""

    def __init__(self, node) -> None:
        from std_msgs.msg import Float64MultiArray

        self.node = node
        self.subscription = node.create_subscription(Float64MultiArray, "task_error", self.on_task_error, 100)
        self.first_ns: int | None = None
        self.next_print = 0.0
        self.count = 0
        self.converged_at: float | None = None
        self.last: np.ndarray | None = None

    def on_task_error(self, message) -> None:
        now = self.node.get_clock().now().nanoseconds
        if self.first_ns is None:
            self.first_ns = now
            names = message.layout.dim[0].label.split(",") if message.layout.dim else []
            if len(names) != len(message.data):
                names = [f"r_{i + 1}" for i in range(len(message.data))]
            print(f"{'t (s)':>7} {'max|r_i|':>10} " + " ".join(f"{name:>11}" for name in names), flush=True)
        t = (now - self.first_ns) * 1e-9
        r = np.asarray(message.data)
        largest = float(np.max(np.abs(r))) if r.size else 0.0
        self.count += 1
        self.last = r
        converged = largest < TOLERANCE
        if t >= self.next_print or (converged and self.converged_at is None):
            print(f"{t:7.2f} {largest:10.3e} " + " ".join(f"{v:+11.3e}" for v in r), flush=True)
            self.next_print = (np.floor(t / PRINT_PERIOD) + 1) * PRINT_PERIOD
        if converged and self.converged_at is None:
            self.converged_at = t


def spin_until(executor, condition, deadline: float, processes: list[Process]) -> bool:
    """Spin until condition() holds (True) or the deadline passes (False); a process that exits is an error."""
    while not condition():
        if time.monotonic() > deadline:
            return False
        for process in processes:
            if process.exited() is not None:
                raise DemoError(f"{process.name} exited with code {process.exited()}")
        executor.spin_once(timeout_sec=0.05)
    return True


def run(output: Path, timeout: float) -> int:
    import rclpy
    import rclpy.logging
    from rclpy.executors import ExternalShutdownException
    from rclpy.experimental import EventsExecutor
    from rclpy.parameter import Parameter

    from graph_tools.plots.plot_run import PlotRunError, plot_run, read_bag
    from graph_tools.recording.bag_record import BagRecorder
    from graph_tools.recording.bags import BagReadError
    from graph_tools.views.bag_view import BagViewError, bag_view

    start = time.monotonic()
    deadline = start + timeout
    prepare_output(output)
    bag, figure, view = output / "bag", output / "example1.png", output / "example1.html"
    # The processes take SIGINT's disposition from this one: make sure it is not "ignored"
    # (it is when this runs in the background of a non-interactive shell).
    signal.signal(signal.SIGINT, signal.default_int_handler)
    rclpy.init()
    rclpy.logging.set_logger_level("bag_record", rclpy.logging.LoggingSeverity.WARN)  # the terminal is the monitor's
    executor = EventsExecutor()
    recorder = BagRecorder(parameter_overrides=[Parameter("output", value=str(bag))])
    monitor_node = rclpy.create_node("demo_monitor")
    monitor = Monitor(monitor_node)
    executor.add_node(recorder)
    executor.add_node(monitor_node)
    processes: list[Process] = []
    converged = False
    failure = ""
    try:
        for name in ("robot_sim", "kinematic_controller"):
            processes.append(Process(name, PROCESSES[name], output))
        # The target comes last, once the recorder hears the loop's topics: the bag then
        # holds the run from its first cycle.
        ready = spin_until(
            executor,
            lambda: (
                all(recorder.matched(t) for t in ("joint_states", "velocity_commands", "task_error"))
                and monitor.subscription.get_publisher_count() > 0
            ),
            deadline,
            processes,
        )
        if not ready:
            raise DemoError(f"the recorder did not hear robot_sim and kinematic_controller within {timeout:g} s")
        processes.append(Process(EXAMPLE.publisher, PROCESSES[EXAMPLE.publisher], output))
        print(
            f"robot_sim, kinematic_controller and {EXAMPLE.publisher} running (logs in {output}); "
            f"ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']}",
            flush=True,
        )
        converged = spin_until(executor, lambda: monitor.converged_at is not None, deadline, processes)
        if converged:
            print(
                f"converged: every |r_i| < {TOLERANCE:g} after {monitor.converged_at:.3f} s "
                f"(from the first task_error)",
                flush=True,
            )
            tail_end = time.monotonic() + TAIL_AFTER_CONVERGENCE
            spin_until(executor, lambda: time.monotonic() > tail_end, tail_end + 1.0, processes)
        elif monitor.count:
            failure = (
                f"not converged within {timeout:g} s: max|r_i| = {np.max(np.abs(monitor.last)):.3e} "
                f"after {monitor.count} task_error messages"
            )
        else:
            failure = f"no task_error within {timeout:g} s"
    except DemoError as error:
        failure = str(error)
    except (KeyboardInterrupt, ExternalShutdownException):
        failure = "interrupted"
    finally:
        killed = stop(processes, STOP_WAIT)
        recorder.close()
        executor.shutdown()
        recorder.destroy_node()
        monitor_node.destroy_node()
        rclpy.try_shutdown()
    if killed:
        print(f"note: {', '.join(killed)} did not exit within {STOP_WAIT:g} s of SIGINT and were killed")
    for process in processes:
        if process.name not in killed and process.popen.returncode not in (0, -signal.SIGINT):
            print(
                f"note: {process.name} exited with code {process.popen.returncode} on SIGINT (see {process.log_path})"
            )
    if failure:
        sys.stdout.flush()
        print(f"demo failed: {failure}", file=sys.stderr)
        for process in processes:
            print(f"--- {process.log_path} (last lines):\n{process.tail()}", file=sys.stderr)
    if monitor.count:
        try:
            recorded = read_bag(bag)  # once, for the figures and the 3D view
        except (PlotRunError, BagReadError) as error:
            print(f"demo: no figure: {error}", file=sys.stderr)
            print(f"demo: no 3D view: {error}", file=sys.stderr)
            converged = False
        else:
            try:
                print(plot_run(bag, figure, recorded).text())
                print(f"figure: {figure}")
            except PlotRunError as error:
                print(f"demo: no figure: {error}", file=sys.stderr)
                converged = False
            try:
                print(f"3D view: {bag_view(bag, view, run=recorded)[0]}")
            except BagViewError as error:
                print(f"demo: no 3D view: {error}", file=sys.stderr)
    else:
        print(f"bag: {bag}")
    print(f"logs: {', '.join(str(p.log_path) for p in processes)}")
    print(f"wall time: {time.monotonic() - start:.1f} s")
    return 0 if converged and not failure else 1


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m graph_tools.demo", description=__doc__.split("\n\n")[0])
    parser.add_argument("--output", default="results/example1", help="results directory (replaced)")
    parser.add_argument("--timeout", type=float, default=30.0, help="wall seconds before giving up")
    arguments = parser.parse_args(argv)
    domain = isolate_ros()  # before rclpy starts here or in a process: localhost, a domain of our own
    os.environ.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")
    try:
        return run(Path(arguments.output), arguments.timeout)
    except (DemoError, FileNotFoundError) as error:
        print(f"demo: error: {error} (ROS_DOMAIN_ID={domain})", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
