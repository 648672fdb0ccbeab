"""thread_priority and cpu_affinity of robot_sim and kinematic_controller: applied at start
where the system permits, a warning where it refuses, a refusal for a CPU the machine lacks."""

from __future__ import annotations

import errno
import os

import pytest

from kinematic_controller.node import KinematicControllerNode
from robot_sim.node import RobotSimNode
from ros_adapters.realtime import set_process_affinity


def thread_affinities() -> dict[int, set[int]]:
    """Each thread of this process: the CPUs it may run on."""
    return {int(thread): os.sched_getaffinity(int(thread)) for thread in os.listdir("/proc/self/task")}


@pytest.fixture
def restored_scheduling():
    """This process's affinity (every thread) and this thread's scheduler, put back after the test."""
    affinity = os.sched_getaffinity(0)
    policy, priority = os.sched_getscheduler(0), os.sched_getparam(0).sched_priority
    yield affinity
    set_process_affinity(affinity)
    os.sched_setscheduler(0, policy, os.sched_param(priority))


@pytest.mark.parametrize("node_class", [RobotSimNode, KinematicControllerNode])
def test_a_permitted_cpu_affinity_is_applied_to_every_thread(graph, restored_scheduling, node_class):
    cpu = max(restored_scheduling)
    graph.add(node_class, cpu_affinity=[cpu])
    affinities = thread_affinities()
    assert len(affinities) > 1  # rclpy's and DDS's threads are there too
    assert all(cpus == {cpu} for cpus in affinities.values()), affinities


def test_a_permitted_priority_is_applied_to_the_spinning_thread(graph, restored_scheduling, capfd):
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))
        permitted = True
    except PermissionError:
        permitted = False
    os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    graph.add(RobotSimNode, thread_priority=20)
    log = capfd.readouterr().err
    if permitted:
        assert os.sched_getscheduler(0) == os.SCHED_FIFO and os.sched_getparam(0).sched_priority == 20
        assert "thread_priority: SCHED_FIFO priority 20" in log, log
    else:
        assert os.sched_getscheduler(0) == os.SCHED_OTHER and "thread_priority 20 not applied" in log, log


def test_a_refused_priority_is_a_warning_and_the_node_runs(graph, restored_scheduling, capfd, monkeypatch):
    def refuse(*args: object) -> None:
        raise PermissionError(errno.EPERM, os.strerror(errno.EPERM))

    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    sim = graph.add(RobotSimNode, thread_priority=80)
    log = capfd.readouterr().err
    assert "WARN" in log and "thread_priority 80 not applied: Operation not permitted" in log, log
    assert "CAP_SYS_NICE" in log, log
    graph.spin_for(0.2)
    assert sim.sim.steps > 0  # running, with the normal scheduler


def test_a_cpu_this_machine_lacks_is_refused_with_the_reason(graph):
    with pytest.raises(ValueError, match=r"cpu_affinity: \[4096\] are not CPU ids of this machine"):
        graph.add(RobotSimNode, cpu_affinity=[4096])
