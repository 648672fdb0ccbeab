"""The package as a ROS 2 user gets it: `colcon build` in a workspace, executables found like `ros2 run`.

One colcon build (module-scoped) into a temporary workspace `ws/{src,build,install,log}` is
shared by the tests:
- colcon exits 0, and `source install/setup.bash` puts the package on AMENT_PREFIX_PATH;
- every console script setup.py declares is where `ros2 run` looks for it,
  `<get_package_prefix('kinematic_control')>/lib/kinematic_control/<name>`, and executable;
  the package's share files and ament index marker are installed;
- the installed `robot_sim` starts and publishes `joint_states`, with its code from the
  install's site-packages and its robot from the install's share directory (the workspace
  copy of the URDF carries a marker that only the install has), and stops on SIGINT.
"""

from __future__ import annotations

import ast
import importlib.metadata
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile
from sensor_msgs.msg import JointState
from std_msgs.msg import String

pytestmark = pytest.mark.process

PACKAGE = "kinematic_control"
SOURCE = Path(__file__).resolve().parents[1]
# What the package is made of: setup.py's inputs. The Python packages are found below.
PACKAGE_FILES = ("package.xml", "setup.py", "setup.cfg", "resource", "config")
NOT_PACKAGE_FILES = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info")
NOT_PYTHON_PACKAGES = {"test", "benchmarks", "build", "install", "log", "results"}
KR5_JOINTS = [f"joint_a{i}" for i in range(1, 7)]
BUILD_TIMEOUT = 300.0
START_TIMEOUT = 20.0
STOP_TIMEOUT = 10.0
LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)  # as robot_sim publishes it


@dataclass
class Workspace:
    root: Path
    build: subprocess.CompletedProcess[str]
    build_seconds: float
    marker: str  # written into the workspace copy of kuka_kr5.urdf only

    @property
    def prefix(self) -> Path:
        """The package's prefix in colcon's (isolated) install space."""
        return self.root / "install" / PACKAGE

    @property
    def site_packages(self) -> Path:
        version = f"python{sys.version_info.major}.{sys.version_info.minor}"
        return self.prefix / "lib" / version / "site-packages"

    def require_built(self) -> None:
        if self.build.returncode != 0:
            pytest.fail(f"colcon build failed with exit code {self.build.returncode}; see test_colcon_build_succeeds")


def python_packages(root: Path) -> list[str]:
    """Top-level Python packages of the source tree (what find_packages in setup.py starts from)."""
    return sorted(
        path.parent.name
        for path in root.glob("*/__init__.py")
        if path.parent.name not in NOT_PYTHON_PACKAGES and not path.parent.name.startswith(".")
    )


def copy_package(source: Path, destination: Path) -> None:
    """The package's own files only: no .venv, .git, egg-info, build/install/log, results, caches."""
    destination.mkdir(parents=True)
    for name in (*PACKAGE_FILES, *python_packages(source)):
        path = source / name
        if path.is_dir():
            shutil.copytree(path, destination / name, ignore=NOT_PACKAGE_FILES)
        else:
            shutil.copy2(path, destination / name)


def declared_console_scripts(setup_py: Path) -> list[str]:
    """The console_scripts names in setup.py's entry_points, read without running it."""
    for node in ast.walk(ast.parse(setup_py.read_text())):
        if isinstance(node, ast.keyword) and node.arg == "entry_points":
            entry_points = ast.literal_eval(node.value)
            return sorted(spec.split("=")[0].strip() for spec in entry_points["console_scripts"])
    raise AssertionError(f"no entry_points in {setup_py}")


def colcon_environment(workspace: Path) -> dict[str, str]:
    """This process's environment (ROS isolation included) plus what colcon needs from the venv."""
    environment = dict(os.environ)
    venv_bin = str(Path(sys.executable).parent)
    environment["PATH"] = os.pathsep.join([venv_bin, environment.get("PATH", os.defpath)])
    # The ROS wheels install an ament prefix into the venv (sys.prefix/share/ament_index): the underlay.
    environment["AMENT_PREFIX_PATH"] = sys.prefix
    environment["COLCON_HOME"] = str(workspace / "colcon_home")  # no user defaults or mixins
    return environment


def run_environment(workspace: Workspace) -> dict[str, str]:
    """What sourcing install/setup.sh gives a Python package, minus the shell: the install first."""
    environment = dict(os.environ)  # ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE from conftest
    environment["PYTHONPATH"] = str(workspace.site_packages)
    environment["AMENT_PREFIX_PATH"] = os.pathsep.join([str(workspace.prefix), sys.prefix])
    environment["ROS_LOG_DIR"] = str(workspace.root / "ros_log")
    environment.pop("PYTHONSAFEPATH", None)
    return environment


@pytest.fixture(scope="module")
def workspace(tmp_path_factory: pytest.TempPathFactory) -> Workspace:
    root = tmp_path_factory.mktemp("ws")
    source = root / "src" / PACKAGE
    copy_package(SOURCE, source)
    marker = f"colcon-build-test-{uuid.uuid4().hex}"
    urdf = source / "config" / "robots" / "kuka_kr5.urdf"
    urdf.write_text(urdf.read_text() + f"<!-- {marker} -->\n")
    colcon = Path(sys.executable).parent / "colcon"
    assert colcon.is_file(), f"{colcon} is missing: the venv lacks colcon-core (requirements-test.txt)"
    command = [
        str(colcon),
        "build",
        "--base-paths",
        "src",
        "--build-base",
        str(root / "build"),
        "--install-base",
        str(root / "install"),
        "--event-handlers",
        "console_direct+",  # the packages' output too, for the failure message (colcon-output is not installed)
    ]
    start = time.monotonic()
    build = subprocess.run(
        command,
        cwd=root,  # colcon writes its logs to ./log
        env=colcon_environment(root),
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        timeout=BUILD_TIMEOUT,
    )
    return Workspace(root, build, time.monotonic() - start, marker)


def test_colcon_build_succeeds(workspace: Workspace) -> None:
    assert workspace.build.returncode == 0, (
        f"colcon build exited {workspace.build.returncode} after {workspace.build_seconds:.1f} s:\n"
        f"{workspace.build.stdout}"
    )
    assert (workspace.prefix / "share" / PACKAGE / "package.xml").is_file()


def test_sourcing_install_setup_bash_puts_the_package_on_the_ament_prefix_path(workspace: Workspace) -> None:
    """`source install/setup.bash`, as every ROS tutorial says (written by colcon-bash)."""
    workspace.require_built()
    setup_bash = workspace.root / "install" / "setup.bash"
    assert setup_bash.is_file(), f"colcon wrote no {setup_bash} (colcon-bash missing from requirements-test.txt?)"
    unset = ("AMENT_PREFIX_PATH", "COLCON_PREFIX_PATH")  # a fresh shell's: the install alone
    environment = {key: value for key, value in os.environ.items() if key not in unset}
    sourced = subprocess.run(
        ["bash", "-c", f'source {setup_bash} && echo "$AMENT_PREFIX_PATH"'],
        env=environment,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert sourced.returncode == 0, sourced.stderr
    assert str(workspace.prefix) in sourced.stdout.strip().split(os.pathsep), sourced.stdout


def test_every_executable_is_found_like_ros2_run(workspace: Workspace, monkeypatch: pytest.MonkeyPatch) -> None:
    workspace.require_built()
    from ament_index_python.packages import get_package_prefix, get_package_share_directory

    monkeypatch.setenv("AMENT_PREFIX_PATH", os.pathsep.join([str(workspace.prefix), sys.prefix]))
    prefix = Path(get_package_prefix(PACKAGE))
    assert prefix == workspace.prefix
    assert Path(get_package_share_directory(PACKAGE)) == prefix / "share" / PACKAGE

    declared = declared_console_scripts(SOURCE / "setup.py")
    assert declared, "setup.py declares no console_scripts"
    missing = [
        name
        for name in declared
        if not (prefix / "lib" / PACKAGE / name).is_file() or not os.access(prefix / "lib" / PACKAGE / name, os.X_OK)
    ]
    assert not missing, f"not installed as executables in {prefix / 'lib' / PACKAGE}: {missing}"

    installed = {
        entry_point.name
        for distribution in importlib.metadata.distributions(path=[str(workspace.site_packages)])
        for entry_point in distribution.entry_points.select(group="console_scripts")
    }
    assert installed == set(declared), "the install's metadata and setup.py disagree on the console scripts"

    for relative in (
        f"share/{PACKAGE}/package.xml",
        f"share/{PACKAGE}/config/robots/kuka_kr5.urdf",
        f"share/{PACKAGE}/config/robots/kuka_kr5.srdf",
        f"share/{PACKAGE}/config/worlds/kr5_table.yaml",
        f"share/ament_index/resource_index/packages/{PACKAGE}",
    ):
        assert (prefix / relative).is_file(), f"{relative} is not installed in {prefix}"


def test_installed_code_and_robots_come_from_the_install(workspace: Workspace) -> None:
    """With the run environment, imports resolve into the install, not the source tree or the venv's editable."""
    workspace.require_built()
    probe = (
        "import json, control_core, ros_adapters, graph_tools, kinematic_controller, robot_sim, task_publishers\n"
        "from control_core.model import robots\n"
        "print(json.dumps({m.__name__: m.__file__ for m in "
        "(control_core, ros_adapters, graph_tools, kinematic_controller, robot_sim, task_publishers)} "
        "| {'urdf': str(robots.urdf_path('kuka_kr5'))}))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", probe],
        env=run_environment(workspace),
        cwd=workspace.root,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 0, result.stderr
    origins = json.loads(result.stdout)
    urdf = Path(origins.pop("urdf"))
    for module, file in origins.items():
        assert Path(file).is_relative_to(workspace.site_packages), f"{module} imported from {file}"
    assert urdf == workspace.prefix / "share" / PACKAGE / "config" / "robots" / "kuka_kr5.urdf"


def stop(process: subprocess.Popen, timeout: float) -> bool:
    """SIGINT, as Ctrl-C under `ros2 run`; SIGKILL if it is still running after `timeout`. True if it stopped."""
    if process.poll() is not None:
        return True
    process.send_signal(signal.SIGINT)
    try:
        process.wait(timeout=timeout)
        return True
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()
        return False


def test_installed_robot_sim_starts_and_publishes(
    workspace: Workspace, graph, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    workspace.require_built()
    from ament_index_python.packages import get_package_prefix

    monkeypatch.setenv("AMENT_PREFIX_PATH", os.pathsep.join([str(workspace.prefix), sys.prefix]))
    executable = Path(get_package_prefix(PACKAGE)) / "lib" / PACKAGE / "robot_sim"  # as `ros2 run` finds it
    states: list[JointState] = []
    descriptions: list[String] = []
    node = graph.node("colcon_build_test")
    node.create_subscription(JointState, "joint_states", states.append, 10)
    node.create_subscription(String, "robot_description", descriptions.append, LATCHED)

    stdout_path, stderr_path = tmp_path / "robot_sim.stdout", tmp_path / "robot_sim.stderr"
    with stdout_path.open("w") as stdout, stderr_path.open("w") as stderr:
        process = subprocess.Popen(
            [str(executable), "--ros-args", "-p", "robot:=kuka_kr5"],
            env=run_environment(workspace),
            cwd=tmp_path,  # not the source tree: nothing can be found from the working directory
            stdin=subprocess.DEVNULL,
            stdout=stdout,
            stderr=stderr,
        )

    def output() -> str:
        return f"exit code {process.poll()}\nstdout:\n{stdout_path.read_text()}\nstderr:\n{stderr_path.read_text()}"

    try:
        try:
            graph.spin_until(
                lambda: (states and descriptions) or process.poll() is not None,
                START_TIMEOUT,
                "joint_states and robot_description from the installed robot_sim",
            )
        except AssertionError as error:
            raise AssertionError(
                f"{error}: got {len(states)} joint_states, {len(descriptions)} robot_description "
                f"(publishers matched: joint_states {node.count_publishers('joint_states')})\n{output()}"
            ) from None
        assert process.poll() is None, f"robot_sim exited early\n{output()}"
        assert list(states[0].name) == KR5_JOINTS, output()
        assert len(states[0].position) == len(KR5_JOINTS)
        assert workspace.marker in descriptions[0].data, (
            "robot_description is not the installed kuka_kr5.urdf (the workspace's copy carries a marker)"
        )
    finally:
        stopped = stop(process, STOP_TIMEOUT)
    assert stopped, f"robot_sim did not exit within {STOP_TIMEOUT} s of SIGINT (killed)\n{output()}"
    assert process.returncode == 0, f"robot_sim exited with {process.returncode} on SIGINT\n{output()}"
