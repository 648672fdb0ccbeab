"""Headless Chromium (Debian's chromium package) for the tests: screenshots and their pixels.

No browser: the test is skipped with the reason, unless KC_REQUIRE_BROWSER=1 (CI sets it),
where that is a failure. WebGL runs on Chromium's software renderer (SwiftShader); the
flags keep the browser off the network and out of the user's profile.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

CHROMIUM = "chromium"
WINDOW = (800, 600)
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-extensions",
    "--disable-default-apps",
    "--hide-scrollbars",
)


def chromium() -> str:
    """The chromium executable; skips (fails with KC_REQUIRE_BROWSER=1) where there is none."""
    path = shutil.which(CHROMIUM)
    if path is None:
        reason = "no chromium on PATH (apt-get install chromium)"
        if os.environ.get("KC_REQUIRE_BROWSER") == "1":
            pytest.fail(f"KC_REQUIRE_BROWSER=1 but {reason}")
        pytest.skip(reason)
    return path


def screenshot(url: str, output: Path, budget_ms: int = 4000, timeout: float = 60.0) -> np.ndarray:
    """Load `url` in headless Chromium for `budget_ms` of virtual time; the picture (H, W, 3) uint8.

    Returns the pixels of the PNG written to `output`; fails with Chromium's output if none.
    """
    with tempfile.TemporaryDirectory(prefix="kc-chromium-") as profile:
        command = [
            chromium(),
            *FLAGS,
            f"--user-data-dir={profile}",
            f"--window-size={WINDOW[0]},{WINDOW[1]}",
            f"--virtual-time-budget={budget_ms}",
            f"--screenshot={output}",
            url,
        ]
        start = time.monotonic()
        result = subprocess.run(command, capture_output=True, text=True, timeout=timeout, check=False)
    assert output.is_file(), f"chromium wrote no screenshot (exit {result.returncode}):\n{result.stderr[-2000:]}"
    print(f"screenshot of {url} in {time.monotonic() - start:.2f} s: {output}")
    return np.asarray(Image.open(output).convert("RGB"))


def orange_pixels(image: np.ndarray) -> int:
    """Pixels of the KR5's KUKA orange (rgb 1, 0.4, 0 lit by meshcat's lights): red high, green
    a quarter to two thirds of it, little blue. meshcat's sky-to-navy background has none."""
    r, g, b = (image[..., channel].astype(float) for channel in range(3))
    return int(np.count_nonzero((r > 120) & (g > 0.25 * r) & (g < 0.65 * r) & (b < 0.25 * r)))
