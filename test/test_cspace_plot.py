"""cspace_plot writes the C-space and phase-plane PNGs, and refuses what it cannot draw in one line."""

from __future__ import annotations

import math

import numpy as np
import pytest
from PIL import Image

from control_core.model.robot_model import RobotModel
from control_core.model.two_link import TwoLinkArm
from control_core.planning.collision import CollisionChecker
from control_core.planning.planner import JointSpacePlanner
from control_core.world.description import shipped_world
from graph_tools.plots import cspace_plot

FAST = ["--grid-step", "5", "--roadmap-time", "0.2"]


def test_both_figures_are_written(tmp_path, capsys):
    output = tmp_path / "map.png"
    assert cspace_plot.main([*FAST, "--output", str(output)]) == 0
    for path in (output, tmp_path / "map_phase_plane.png"):
        with Image.open(path) as image:
            assert image.width > 800 and image.height > 500
            assert len(np.unique(np.asarray(image.convert("L")))) > 20, f"{path.name} looks blank"
    assert "time-optimal duration" in capsys.readouterr().out


def test_the_map_is_the_checkers_verdict_on_the_grid():
    checker = CollisionChecker(RobotModel.shipped("two_link_planar"), shipped_world("two_link_notes"), margin=0.01)
    axes, free = cspace_plot.cspace_grid(JointSpacePlanner(checker, "RRT"), math.radians(5.0))
    assert free.shape == (73, 73) and axes[0][[0, -1]] == pytest.approx([-math.pi, math.pi])  # bounded: both ends
    cells = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    expected = TwoLinkArm().circle_clearance(cells, np.array([-1.0, 1.0]), 0.5, 0.04, 0.08) >= 0.01
    assert np.array_equal(free, expected)


@pytest.mark.parametrize(
    ("arguments", "reason"),
    [
        (["--robot", "kuka_kr5"], "a C-space map needs a robot of 2 joints, 'kuka_kr5' has 6"),
        (["--goal", "1.5708", "1.5708"], "no path to draw: the goal is in collision"),
        (["--world", "moon"], "no shipped world 'moon'"),
    ],
)
def test_what_cannot_be_drawn_is_refused_in_one_line(tmp_path, capsys, arguments, reason):
    assert cspace_plot.main([*FAST, *arguments, "--output", str(tmp_path / "x.png")]) == 2
    error = capsys.readouterr().err.strip()
    assert error.startswith(f"cspace_plot: error: {reason}") and "\n" not in error, error
    assert not list(tmp_path.iterdir())
