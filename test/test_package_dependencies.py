"""package.xml declares what the package imports (issue 11, point 6): every third-party import
of every module of the installed Python packages, at the top or inside a function, maps to a
rosdep key that package.xml has as an exec_depend, so `rosdep install` on a ROS machine gets
everything the nodes and tools need."""

from __future__ import annotations

import ast
import sys
import xml.etree.ElementTree as ElementTree
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The top-level packages setup.py installs (find_packages without test and benchmarks).
PACKAGES = (
    "control_core",
    "ros_adapters",
    "robot_sim",
    "kinematic_controller",
    "joint_controllers",
    "path_planning",
    "task_publishers",
    "graph_tools",
)

#: Import name -> rosdep key (None: from PyPI only, no rosdep key; package.xml says so in a comment).
ROSDEP_KEYS: dict[str, str | None] = {
    "rclpy": "rclpy",
    "ament_index_python": "ament_index_python",
    "builtin_interfaces": "builtin_interfaces",
    "rcl_interfaces": "rcl_interfaces",
    "pinocchio": "pinocchio",
    "eigenpy": "eigenpy",  # pinocchio's numpy bindings, imported directly for eigenpy.LLT
    "numpy": "python3-numpy",
    "yaml": "python3-yaml",
    "matplotlib": "python3-matplotlib",
    "rosbags": "python3-rosbags-pip",
    "tqdm": "python3-tqdm",
    "scipy": "python3-scipy",
    # coal (collision) comes with pinocchio: inside the pin wheel; ros-jazzy-pinocchio depends on it.
    "coal": "pinocchio",
    # planning: OMPL's Python bindings and toppra from PyPI (package.xml says so in a comment).
    "ompl": None,
    "toppra": None,
    # live_view and bag_view: meshcat and the two packages its server glue imports, which pip
    # installs with it (`pip install meshcat==0.3.2`).
    "meshcat": None,
    "tornado": None,
    "umsgpack": None,
    # the acrobot's LQR (control_core/control/lqr.py): python-control, `pip install control==0.10.2`.
    "control": None,
}


def rosdep_key(module: str) -> str | None:
    """The rosdep key of a top-level import name; ROS message packages are their own keys."""
    if module in ROSDEP_KEYS:
        return ROSDEP_KEYS[module]
    if module.endswith("_msgs") or module.endswith("_srvs"):
        return module
    raise KeyError(f"no rosdep key known for '{module}': add it to ROSDEP_KEYS and to package.xml")


def third_party_imports() -> dict[str, list[str]]:
    """Top-level import name -> the modules (paths) importing it, stdlib and the package's own left out."""
    imports: dict[str, list[str]] = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text(), str(path))):
                if isinstance(node, ast.Import):
                    names = [alias.name for alias in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                    names = [node.module]
                else:
                    continue
                for name in names:
                    top = name.split(".")[0]
                    if top not in sys.stdlib_module_names and top not in PACKAGES:
                        imports.setdefault(top, []).append(str(path.relative_to(ROOT)))
    return imports


def exec_depends() -> set[str]:
    root = ElementTree.parse(ROOT / "package.xml").getroot()
    return {element.text.strip() for tag in ("exec_depend", "depend") for element in root.iter(tag)}


def test_the_scan_finds_the_imports_it_must():
    imports = third_party_imports()
    for module in ("rclpy", "numpy", "pinocchio", "yaml", "tf2_msgs", "rosbags", "meshcat"):
        assert module in imports, f"no module imports {module}: the scan is broken"


def test_every_import_of_the_package_is_an_exec_depend_of_package_xml():
    declared = exec_depends()
    missing = {
        key: sorted(set(paths))[:3]
        for module, paths in third_party_imports().items()
        if (key := rosdep_key(module)) is not None and key not in declared
    }
    assert not missing, f"package.xml lacks these exec_depends (key: importers): {missing}"


def test_package_xml_says_which_imports_have_no_rosdep_key():
    text = (ROOT / "package.xml").read_text()
    for module, key in ROSDEP_KEYS.items():
        if key is None:
            assert module in text, f"package.xml's comments do not say where {module} comes from"
