"""The 3D scene of a run in meshcat: the robot, the world's objects, the target frame and the paths.

The robot is drawn from its URDF's <visual> elements by pinocchio's MeshcatVisualizer (the
geometry model of `pin.buildGeomFromUrdfString`); the target frame H_d is three rods (x red,
y green, z blue); the world's objects (control_core.world) are grey solids at their poses (a
plane is a 4 m square, 1 mm thick, its top face on the plane); the end-effector path (by FK of
q) and the reference path s_d are polylines, and so is a planned joint trajectory's tool path
(FK of its points). No rclpy here: the live_view node and bag_view drive this core.

Every meshcat command goes through a `SceneRecorder`, a meshcat window that keeps the scene
tree, as meshcat's server does, and forwards the command to a live server if it has one.
`SceneRecorder.html()` is then the whole scene as one self-contained HTML file (meshcat's
JavaScript client inlined, the commands as base64 data: URLs), so a recorded run opens from
disk with no server and no network. `RobotScene.animate` adds a recorded run as a meshcat
animation (robot and target frame keyed per frame) that plays in that file; `export_run`
writes it.

Coordinates are the robot's base frame, z up (meshcat's own convention), in metres.
"""

from __future__ import annotations

import base64
import html
import warnings
from collections import deque
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
import pinocchio as pin
import umsgpack

with warnings.catch_warnings():  # meshcat 0.3.2 imports pyzmq's deprecated zmq.eventloop.ioloop
    warnings.filterwarnings("ignore", "zmq.eventloop.ioloop is deprecated", DeprecationWarning)
    import meshcat
    import meshcat.geometry as mg
    from meshcat.animation import Animation
    from meshcat.servers.tree import SceneTree, find_node, walk
    from meshcat.visualizer import ViewerWindow
    from pinocchio.visualize import MeshcatVisualizer

from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.pose_reference import PoseReference
from control_core.world.description import World, WorldObject

ROBOT, TARGET, WORLD, FORCE = "robot", "target", "world", "force"
#: The measured force's arrow: radius [m] and colour (a unit cylinder scaled to the force's length).
FORCE_RADIUS, FORCE_COLOR = 0.005, 0xD62728
#: The arrow's length per newton [m/N] (live_view's `force_scale`, bag_view's --force-scale).
DEFAULT_FORCE_SCALE = 0.01
#: The world's objects: colour and opacity; a plane's drawn square [m] and thickness [m].
WORLD_COLOR, WORLD_OPACITY = 0x9E9E9E, 0.6
PLANE_SIZE, PLANE_THICKNESS = 4.0, 1e-3
END_EFFECTOR_PATH, REFERENCE_PATH = "paths/end_effector", "paths/reference"
END_EFFECTOR_COLOR, REFERENCE_COLOR = 0x1F77B4, 0xFF7F0E  # matplotlib's tab:blue and tab:orange, as plot_run
PLANNED_PATH, PLANNED_COLOR = "paths/planned", 0x2CA02C  # tab:green
#: The target frame's axes: length and radius of the x (red), y (green), z (blue) rods [m].
AXIS_LENGTH, AXIS_RADIUS = 0.12, 0.006
AXIS_COLORS = {"x": 0xE41A1C, "y": 0x4DAF4A, "z": 0x377EB8}
#: meshcat's cylinder runs along its y axis: these turn it onto x, y, z and put it at half length.
AXIS_PLACEMENTS = {
    "x": np.array([[0.0, 1, 0, AXIS_LENGTH / 2], [-1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]),
    "y": np.array([[1.0, 0, 0, 0], [0, 1, 0, AXIS_LENGTH / 2], [0, 0, 1, 0], [0, 0, 0, 1]]),
    "z": np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, AXIS_LENGTH / 2], [0, 0, 0, 1]]),
}
#: Where the camera looks from, as a multiple of the robot's reach, in the base frame [-].
CAMERA_DIRECTION = np.array([1.5, -1.5, 1.0])
#: A path point closer than this to the previous one is not added (a robot at rest adds none) [m].
PATH_RESOLUTION = 1e-3
FRAMES_PER_SECOND = 30


class SceneRecorder:
    """A meshcat window that keeps the scene tree its commands build, and forwards them.

    Args:
        forward_to: a live meshcat window (`meshcat.visualizer.ViewerWindow`) to send every
            command on to, or None for a scene kept only to be written as HTML.
    """

    def __init__(self, forward_to: ViewerWindow | None = None) -> None:
        self.tree = SceneTree()
        self.forward_to = forward_to

    @property
    def web_url(self) -> str | None:
        """The live viewer's address (http://127.0.0.1:PORT/static/), None without a server."""
        return self.forward_to.web_url if self.forward_to is not None else None

    def send(self, command: object) -> None:
        """Keep the command in the tree (meshcat's server's rules) and forward it."""
        lowered = command.lower()
        kind, data = lowered["type"], umsgpack.packb(lowered)
        path = [entry for entry in lowered["path"].split("/") if entry]
        if kind == "delete":
            if path:
                find_node(self.tree, path[:-1]).pop(path[-1], None)
            else:
                self.tree = SceneTree()
        else:
            node = find_node(self.tree, path)
            if kind == "set_object":
                node.object, node.properties = data, []
            elif kind == "set_transform":
                node.transform = data
            elif kind == "set_property":
                node.properties.append(data)
            elif kind == "set_animation":
                node.animation = data
        if self.forward_to is not None:
            self.forward_to.send(command)

    def transform(self, path: str) -> np.ndarray | None:
        """The last 4 x 4 transform set at `path` ("meshcat/robot/visuals/link_1_0"), or None."""
        node = find_node(self.tree, [entry for entry in path.split("/") if entry])
        if node.transform is None:
            return None
        return np.array(umsgpack.unpackb(node.transform)["matrix"], dtype=float).reshape(4, 4).T

    def has_object(self, path: str) -> bool:
        return find_node(self.tree, [entry for entry in path.split("/") if entry]).object is not None

    def html(self, title: str = "kinematic_control") -> str:
        """The scene as one self-contained HTML page: meshcat's client inlined, no URL fetched."""
        blobs, animations = [], []
        for node in walk(self.tree):
            blobs += [node.object] if node.object is not None else []
            blobs += node.properties
            blobs += [node.transform] if node.transform is not None else []
            animations += [node.animation] if node.animation is not None else []
        blobs += animations  # once every object they move exists
        commands = ",\n".join(f'"{base64.b64encode(blob).decode("ascii")}"' for blob in blobs)
        return HTML_TEMPLATE.format(title=html.escape(title), client=meshcat_client(), commands=commands)

    def write_html(self, output: str | Path, title: str = "kinematic_control") -> Path:
        output = Path(output)
        output.parent.mkdir(parents=True, exist_ok=True)
        output.write_text(self.html(title), encoding="utf-8")
        return output


def meshcat_client() -> str:
    """meshcat's JavaScript viewer (three.js included), from the installed wheel."""
    return (resources.files("meshcat") / "viewer" / "dist" / "main.min.js").read_text(encoding="utf-8")


# The commands run in order once the client is loaded (data: URLs, as meshcat's own static_html).
HTML_TEMPLATE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>body {{ margin: 0; }} #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>
{client}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var commands = [
{commands}
];
(async () => {{
  for (const command of commands) {{
    const buffer = await (await fetch("data:application/octet-binary;base64," + command)).arrayBuffer();
    viewer.handle_command_bytearray(new Uint8Array(buffer));
  }}
  document.body.dataset.loaded = commands.length;
}})();
</script>
</body>
</html>
"""


def end_effector_path(robot: RobotModel, joint_positions: np.ndarray, frame: str | None = None) -> np.ndarray:
    """(samples, 3) positions of `frame` (default: the robot's default end effector) by forward
    kinematics of joint_positions (samples, n), in the robot's joint order [m]."""
    kinematics = Kinematics(robot)
    frame_id = robot.frame_id(frame or robot.default_end_effector)
    path = np.empty((len(joint_positions), 3))
    for row, q in enumerate(joint_positions):
        kinematics.update(q)
        path[row] = kinematics.placement(frame_id).translation
    return path


class PathTrace:
    """The last `capacity` points of a path, each at least PATH_RESOLUTION from the one before [m]."""

    def __init__(self, capacity: int) -> None:
        self.points: deque[np.ndarray] = deque(maxlen=capacity)

    def add(self, point: np.ndarray) -> bool:
        """Add a point; False (and nothing added) when it is within PATH_RESOLUTION of the last."""
        if self.points and np.linalg.norm(point - self.points[-1]) < PATH_RESOLUTION:
            return False
        self.points.append(np.array(point, dtype=float))
        return True

    def array(self) -> np.ndarray:
        return np.array(self.points).reshape(-1, 3)


def force_arrow(origin: np.ndarray, force: np.ndarray, scale: float) -> tuple[np.ndarray, list[float]]:
    """The arrow of a force f [N] from `origin` [m], `scale` [m/N] long per newton, as meshcat's unit
    cylinder (along its y axis, centred): a rigid pose (4, 4) whose y axis is f's direction and
    whose origin is origin + (l / 2) f / |f|, and the stretch (3,) of the cylinder's axes, [1, l, 1]
    with l = scale |f| (all 0 for a zero force: collapsed to a point, hidden)."""
    length = float(np.linalg.norm(force)) * scale
    pose = np.eye(4)
    pose[:3, 3] = origin
    if length == 0.0:
        return pose, [0.0, 0.0, 0.0]
    direction = np.asarray(force, float) / np.linalg.norm(force)
    # an orthonormal, right-handed frame whose y is the force's direction
    helper = np.array([1.0, 0, 0]) if abs(direction[0]) < 0.9 else np.array([0, 0, 1.0])
    x_axis = np.cross(direction, helper)
    x_axis /= np.linalg.norm(x_axis)
    pose[:3, :3] = np.column_stack([x_axis, direction, np.cross(x_axis, direction)])
    pose[:3, 3] += 0.5 * length * direction
    return pose, [1.0, length, 1.0]


@dataclass(frozen=True)
class RecordedRun:
    """What a run's animation is made of: q(t) and, if recorded, the target pose H_d(t).

    Attributes:
        times: of the joint samples [s from the run's start]; joint_positions (samples, n) in
            the robot's joint order.
        target_times, target_rotations (samples, 3, 3), target_positions (samples, 3): the
            reference pose samples, empty when none was recorded; the positions are also drawn
            as the reference path.
        force_times, force_origins (samples, 3) [m], forces (samples, 3) [N]: the measured force
            in the base frame and the sensor frame's origin it is drawn from, empty when none
            was recorded; force_scale: the arrow's length per newton [m/N].
    """

    times: np.ndarray
    joint_positions: np.ndarray
    target_times: np.ndarray
    target_rotations: np.ndarray
    target_positions: np.ndarray
    force_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    force_origins: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    forces: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    force_scale: float = DEFAULT_FORCE_SCALE


class RobotScene:
    """A robot, its target frame and its paths in one meshcat scene.

    Args:
        robot: the model; its URDF's visuals are what is drawn (a URDF without any draws
            only the frames and paths).
        recorder: the window the commands go to (a new one with no server by default).
        end_effector_frame: the frame whose path is traced (default: the robot's default).
        path_capacity: points kept per path.
        world: the static objects to draw (none by default).
    """

    def __init__(
        self,
        robot: RobotModel,
        recorder: SceneRecorder | None = None,
        end_effector_frame: str | None = None,
        path_capacity: int = 5000,
        world: World | None = None,
    ) -> None:
        self.robot = robot
        self.recorder = recorder or SceneRecorder()
        self.viewer = meshcat.Visualizer(window=self.recorder)
        self.visual_model = pin.buildGeomFromUrdfString(robot.model, robot.urdf, pin.GeometryType.VISUAL)
        self.visualizer = MeshcatVisualizer(robot.model, pin.GeometryModel(), self.visual_model)
        self.visualizer.initViewer(viewer=self.viewer)
        self.visualizer.loadViewerModel(rootNodeName=ROBOT)
        self.end_effector_frame = end_effector_frame or robot.default_end_effector
        self._frame = robot.frame_id(self.end_effector_frame)
        self._kinematics = Kinematics(robot)
        self.end_effector_path = PathTrace(path_capacity)
        self.reference_path = PathTrace(path_capacity)
        self._target_shown = False
        self._force_shown = False
        self._stale_paths: set[str] = set()
        self.show(robot.initial_positions)
        self.place_camera()
        for item in (world or World()).objects:
            self.draw_object(item)

    def show_force(self, origin: np.ndarray, force: np.ndarray, scale: float) -> None:
        """The measured force f [N, base frame] as an arrow from `origin` [m], `scale` [m/N] long per
        newton (a zero force hides it; see `force_arrow`)."""
        self._draw_force()
        pose, stretch = force_arrow(origin, force, scale)
        self.viewer[FORCE].set_transform(pose @ np.diag([*stretch, 1.0]))

    def _draw_force(self) -> None:
        if not self._force_shown:
            material = mg.MeshLambertMaterial(color=FORCE_COLOR)
            self.viewer[FORCE].set_object(mg.Cylinder(1.0, FORCE_RADIUS), material)
            self._force_shown = True

    def draw_object(self, item: WorldObject) -> None:
        """One world object at `world/<name>`, at its pose in the base frame."""
        material = mg.MeshLambertMaterial(color=WORLD_COLOR, opacity=WORLD_OPACITY, transparent=True)
        size = item.dimensions
        shape_in_object = np.eye(4)
        if item.shape == "box":
            geometry = mg.Box(list(size["size"]))
        elif item.shape == "sphere":
            geometry = mg.Sphere(size["radius"])
        elif item.shape == "cylinder":
            geometry = mg.Cylinder(size["length"], size["radius"])
            shape_in_object = AXIS_PLACEMENTS["z"].copy()  # meshcat's cylinder axis (y) onto z, centred
            shape_in_object[:3, 3] = 0.0
        else:  # plane: the solid z <= 0 of its frame, drawn as a thin square under z = 0
            geometry = mg.Box([PLANE_SIZE, PLANE_SIZE, PLANE_THICKNESS])
            shape_in_object[2, 3] = -PLANE_THICKNESS / 2
        pose = np.eye(4)
        pose[:3, :3], pose[:3, 3] = item.rotation, item.position
        node = self.viewer[f"{WORLD}/{item.name}"]
        node.set_object(geometry, material)
        node.set_transform(pose @ shape_in_object)

    def place_camera(self) -> None:
        """Look at the base from CAMERA_DIRECTION times the robot's reach at its initial q."""
        frames = np.array([self._kinematics.placement(i).translation for i in range(len(self.robot.frame_names))])
        reach = max(float(np.max(np.linalg.norm(frames, axis=1))), 0.2)
        x, y, z = (CAMERA_DIRECTION * reach).tolist()
        # The camera's frame is meshcat's y-up one: (x, y, z) of the base frame is (x, z, -y) there.
        self.viewer["/Cameras/default/rotated/<object>"].set_property("position", [x, z, -y])

    def _draw_target(self) -> None:
        for axis, placement in AXIS_PLACEMENTS.items():
            rod = self.viewer[f"{TARGET}/{axis}"]
            rod.set_object(mg.Cylinder(AXIS_LENGTH, AXIS_RADIUS), mg.MeshLambertMaterial(color=AXIS_COLORS[axis]))
            rod.set_transform(placement)

    @property
    def visual_paths(self) -> list[str]:
        """The scene paths of the robot's visuals ("meshcat/robot/visuals/link_1_0", ...)."""
        names = [
            self.visualizer.getViewerNodeName(g, pin.GeometryType.VISUAL) for g in self.visual_model.geometryObjects
        ]
        return [self.viewer[name].path.lower().lstrip("/") for name in names]

    def show(self, q: np.ndarray, trace: bool = False) -> np.ndarray:
        """Place the robot at q (n,) [rad, m]; with `trace`, add the end effector to its path
        (drawn by `draw_paths`). Returns the end effector's position [m].
        """
        self.visualizer.display(np.asarray(q, dtype=float))
        position = self.end_effector_position(q)
        if trace and self.end_effector_path.add(position):
            self._stale_paths.add(END_EFFECTOR_PATH)
        return position

    def end_effector_position(self, q: np.ndarray) -> np.ndarray:
        """s_e(q) of the traced frame [m], by FK alone (nothing drawn)."""
        self._kinematics.update(q)
        return self._kinematics.placement(self._frame).translation.copy()

    def show_target(self, rotation: np.ndarray, position: np.ndarray, trace: bool = False) -> None:
        """Place the target frame at H_d = [R_d s_d; 0 1]; with `trace`, add s_d to the reference path."""
        if not self._target_shown:
            self._draw_target()
            self._target_shown = True
        self.viewer[TARGET].set_transform(PoseReference(position, rotation).homogeneous())
        if trace:
            self.add_reference_point(position)

    def add_reference_point(self, position: np.ndarray) -> None:
        """Extend the reference path by s_d [m] (drawn by `draw_paths`)."""
        if self.reference_path.add(np.asarray(position, dtype=float)):
            self._stale_paths.add(REFERENCE_PATH)

    def draw_paths(self) -> None:
        """Redraw the paths that grew since they were last drawn."""
        traces = {END_EFFECTOR_PATH: self.end_effector_path, REFERENCE_PATH: self.reference_path}
        colors = {END_EFFECTOR_PATH: END_EFFECTOR_COLOR, REFERENCE_PATH: REFERENCE_COLOR}
        for name in sorted(self._stale_paths):
            self.draw_path(name, traces[name].array(), colors[name])
        self._stale_paths.clear()

    def draw_planned_path(self, joint_positions: np.ndarray) -> np.ndarray:
        """The tool path of a planned trajectory (samples, n) in the robot's joint order, by FK; returns it [m]."""
        path = end_effector_path(self.robot, joint_positions, self.end_effector_frame)
        self.draw_path(PLANNED_PATH, path, PLANNED_COLOR)
        return path

    def draw_path(self, name: str, points: np.ndarray, color: int) -> None:
        """A polyline through points (samples, 3) [m] at scene path `name`, replacing the old one."""
        if len(points) < 2:
            return
        geometry = mg.PointsGeometry(np.asarray(points, dtype=np.float32).T)
        self.viewer[name].set_object(mg.Line(geometry, mg.LineBasicMaterial(color=color, linewidth=2)))

    def animate(self, run: RecordedRun, fps: int = FRAMES_PER_SECOND) -> int:
        """The run as a meshcat animation that plays once: robot, target and force arrow keyed at `fps`,
        each frame the last sample at or before its time; the whole paths drawn. Returns the frames.
        """
        duration = float(run.times[-1] - run.times[0]) if len(run.times) else 0.0
        frames = int(np.floor(duration * fps + 1e-9)) + 1  # both ends, whatever the round-off
        times = run.times[0] + np.arange(frames) / fps
        joint_rows = np.clip(np.searchsorted(run.times, times, side="right") - 1, 0, len(run.times) - 1)
        path = end_effector_path(self.robot, run.joint_positions, self.end_effector_frame)
        self.draw_path(END_EFFECTOR_PATH, path, END_EFFECTOR_COLOR)
        if len(run.target_positions) > 1:
            self.draw_path(REFERENCE_PATH, run.target_positions, REFERENCE_COLOR)
        if len(run.target_times):
            self.show_target(run.target_rotations[0], run.target_positions[0])
        if len(run.force_times):
            self._draw_force()
        animation = Animation(default_framerate=fps)
        live_viewer = self.visualizer.viewer
        try:
            for frame, row in enumerate(joint_rows):
                with animation.at_frame(self.viewer, frame) as keyed:
                    self.visualizer.viewer = keyed  # MeshcatVisualizer sets its transforms on `viewer`
                    self.visualizer.display(run.joint_positions[row])
                    if len(run.target_times):
                        target = max(int(np.searchsorted(run.target_times, times[frame], side="right")) - 1, 0)
                        keyed[TARGET].set_transform(
                            PoseReference(run.target_positions[target], run.target_rotations[target]).homogeneous()
                        )
                    if len(run.force_times):
                        # the animation keys position and quaternion: the stretch is its own track
                        sample = max(int(np.searchsorted(run.force_times, times[frame], side="right")) - 1, 0)
                        pose, stretch = force_arrow(run.force_origins[sample], run.forces[sample], run.force_scale)
                        keyed[FORCE].set_transform(pose)
                        keyed[FORCE].set_property("scale", "vector3", stretch)
        finally:
            self.visualizer.viewer = live_viewer
        self.show(run.joint_positions[0])
        self.viewer.set_animation(animation, play=True, repetitions=1)
        return frames


def export_run(
    robot: RobotModel,
    run: RecordedRun,
    output: str | Path,
    title: str,
    end_effector_frame: str | None = None,
    world: World | None = None,
) -> tuple[Path, int]:
    """The run's animated scene (with the world's objects) as one self-contained HTML file;
    returns it and its frame count."""
    scene = RobotScene(robot, SceneRecorder(), end_effector_frame, world=world)
    frames = scene.animate(run)
    return scene.recorder.write_html(output, title), frames
