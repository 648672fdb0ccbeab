"""The acrobot's pictures: the LQR's basin on a grid of starts (summary and PNG), the swing-up's PNG."""

from __future__ import annotations

import numpy as np
from PIL import Image

from graph_tools.plots.region_of_attraction import AttractionMap, main
from graph_tools.plots.swing_up_plot import main as swing_up_plot


def test_largest_safe_offset_is_the_largest_square_of_balanced_starts():
    offsets = np.array([-0.2, -0.1, 0.0, 0.1, 0.2])
    balanced = np.ones((5, 5), dtype=bool)
    balanced[4, 0] = False  # a corner of the +-0.2 square falls
    assert AttractionMap("x", offsets, balanced).largest_safe_offset() == 0.1
    balanced[2, 3] = False  # (0, 0.1) falls: only the start at rest upright is safe
    assert AttractionMap("x", offsets, balanced).largest_safe_offset() == 0.0
    assert AttractionMap("x", offsets, balanced).fraction == 23 / 25


def test_every_start_within_0_05_rad_balances_and_the_map_is_written(tmp_path, capsys):
    """The +-0.05 rad square on both joints, the offset the issue balances from."""
    output = tmp_path / "roa.png"
    assert main(["--robot", "acrobot_spong", "--extent", "0.05", "--points", "3", "--output", str(output)]) == 0
    summary = capsys.readouterr().out
    assert "100.0 % of 9 starts balanced" in summary and "+-0.0500 rad" in summary, summary
    with Image.open(output) as image:
        assert image.size[0] > 300 and image.size[1] > 300


def test_swing_up_plot_writes_the_three_panels(tmp_path, capsys):
    output = tmp_path / "swing_up.png"
    assert swing_up_plot(["--duration", "2", "--output", str(output)]) == 0
    assert "acrobot_spong: |x - x*| < 1e-3 never" in capsys.readouterr().out  # 2 s is too short to balance
    with Image.open(output) as image:
        assert image.size[1] > image.size[0] * 0.7  # three stacked panels
