"""Where the shipped robot descriptions (config/robots/*.urdf) are found.

In a colcon workspace they are in the package's share directory, found through the ament
index; in a pip install they are under sys.prefix/share/kinematic_control; in a source
checkout they are beside this package.
"""

from __future__ import annotations

import sys
from pathlib import Path

PACKAGE = "kinematic_control"


def share_directory() -> Path:
    """The directory holding config/ for this install."""
    try:
        from ament_index_python.packages import (
            PackageNotFoundError,
            get_package_share_directory,
        )

        try:
            return Path(get_package_share_directory(PACKAGE))
        except (PackageNotFoundError, OSError):  # OSError: no AMENT_PREFIX_PATH at all
            pass
    except ImportError:
        pass
    source_tree = Path(__file__).resolve().parents[2]
    if (source_tree / "config" / "robots").is_dir():
        return source_tree
    return Path(sys.prefix) / "share" / PACKAGE


def robots_directory() -> Path:
    return share_directory() / "config" / "robots"


def available() -> list[str]:
    """Names of the shipped robots."""
    return sorted(path.stem for path in robots_directory().glob("*.urdf"))


def urdf_path(name: str) -> Path:
    """The URDF file of a shipped robot; a ValueError lists the robots there are."""
    path = robots_directory() / f"{name}.urdf"
    if not path.is_file():
        raise ValueError(f"no shipped robot '{name}'; the shipped robots are {', '.join(available())}")
    return path
