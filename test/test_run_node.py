"""run_node, the main loop every executable shares: how it ends when the user stops it early."""

from __future__ import annotations

import rclpy

from ros_adapters.node_support import run_node


def test_ctrl_c_while_the_node_is_still_starting_is_a_clean_shutdown(capsys):
    """SIGINT can come before the node's constructor returns (robot_sim publishes its first
    state from the constructor, so a user or a test may already have heard it): exit 0, no
    traceback, rclpy shut down, as a Ctrl-C during the spin."""

    def interrupted_start():
        raise KeyboardInterrupt

    assert run_node(interrupted_start, ["robot_sim"]) == 0
    assert not rclpy.ok()
    assert "Traceback" not in capsys.readouterr().err
