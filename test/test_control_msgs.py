"""control_msgs as set-up builds it (interfaces/control_msgs): ROS 2 Jazzy's types and type hashes.

The PyPI wheels have no control_msgs; `make venv` builds the part of Jazzy's control_msgs 5.x
this package uses (action/FollowJointTrajectory, msg/JointTrajectoryControllerState,
msg/JointJog, msg/JointTolerance, msg/JointComponentTolerance) with the rosidl generators into
the venv. In a ROS 2 workspace the system's control_msgs is imported instead; these tests hold
for both.

The expected type hashes do not come from that build: rosbags computes them (its own RIHS01
implementation) from the Jazzy release's definitions below, and a rosidl build of Jazzy's
control_msgs elsewhere gave the same values for every control_msgs type the action uses.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
from builtin_interfaces.msg import Duration
from rclpy.action import ActionClient, ActionServer
from rclpy.type_support import check_for_type_support
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from trajectory_msgs.msg import JointTrajectoryPoint

control_msgs_msg = pytest.importorskip(
    "control_msgs.msg", reason="control_msgs is not built: run interfaces/build_interfaces.sh"
)
from control_msgs.action import FollowJointTrajectory  # noqa: E402
from control_msgs.msg import (  # noqa: E402
    JointComponentTolerance,
    JointJog,
    JointTolerance,
    JointTrajectoryControllerState,
)

REPOSITORY = Path(__file__).resolve().parents[1]
# <prefix>/lib/pythonX.Y/site-packages/control_msgs/msg/__init__.py: the prefix control_msgs was installed into.
PREFIX = Path(control_msgs_msg.__file__).resolve().parents[5]
SHARE = PREFIX / "share" / "control_msgs"
ACTION = "control_msgs/action/FollowJointTrajectory"

# ROS 2 Jazzy's control_msgs 5.x (5.3.0 and later, unchanged through 5.10.0): the field and
# constant lines of the release's definitions (docs.ros.org/en/jazzy/p/control_msgs), comments
# dropped; comments do not enter type hashes.
JAZZY_DEFINITIONS = {
    "control_msgs/msg/JointTolerance": """
string name
float64 position
float64 velocity
float64 acceleration
""",
    "control_msgs/msg/JointComponentTolerance": """
uint16 X_AXIS=1
uint16 Y_AXIS=2
uint16 Z_AXIS=3
uint16 TRANSLATION=4
uint16 ROTATION=5
string joint_name
uint16 component
float64 position
float64 velocity
float64 acceleration
""",
    "control_msgs/msg/JointJog": """
std_msgs/Header header
string[] joint_names
float64[] displacements
float64[] velocities
float64 duration
""",
    "control_msgs/msg/JointTrajectoryControllerState": """
std_msgs/Header header
string[] joint_names
trajectory_msgs/JointTrajectoryPoint reference
trajectory_msgs/JointTrajectoryPoint feedback
trajectory_msgs/JointTrajectoryPoint error
trajectory_msgs/JointTrajectoryPoint output
string[] multi_dof_joint_names
trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_reference
trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_feedback
trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_error
trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_output
float64 speed_scaling_factor
""",
    # FollowJointTrajectory.action: goal --- result --- feedback.
    f"{ACTION}_Goal": """
trajectory_msgs/JointTrajectory trajectory
trajectory_msgs/MultiDOFJointTrajectory multi_dof_trajectory
JointTolerance[] path_tolerance
JointComponentTolerance[] component_path_tolerance
JointTolerance[] goal_tolerance
JointComponentTolerance[] component_goal_tolerance
builtin_interfaces/Duration goal_time_tolerance
""",
    f"{ACTION}_Result": """
int32 error_code
int32 SUCCESSFUL = 0
int32 INVALID_GOAL = -1
int32 INVALID_JOINTS = -2
int32 OLD_HEADER_TIMESTAMP = -3
int32 PATH_TOLERANCE_VIOLATED = -4
int32 GOAL_TOLERANCE_VIOLATED = -5
string error_string
""",
    f"{ACTION}_Feedback": """
std_msgs/Header header
string[] joint_names
trajectory_msgs/JointTrajectoryPoint desired
trajectory_msgs/JointTrajectoryPoint actual
trajectory_msgs/JointTrajectoryPoint error
string[] multi_dof_joint_names
trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_desired
trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_actual
trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_error
""",
}

# The types rosidl derives from an action (design.ros2.org "Actions"; rosidl_generator_type_description).
ACTION_DERIVED_DEFINITIONS = {
    f"{ACTION}_SendGoal_Request": f"unique_identifier_msgs/UUID goal_id\n{ACTION}_Goal goal",
    f"{ACTION}_SendGoal_Response": "bool accepted\nbuiltin_interfaces/Time stamp",
    f"{ACTION}_GetResult_Request": "unique_identifier_msgs/UUID goal_id",
    f"{ACTION}_GetResult_Response": f"int8 status\n{ACTION}_Result result",
    f"{ACTION}_FeedbackMessage": f"unique_identifier_msgs/UUID goal_id\n{ACTION}_Feedback feedback",
    **{
        f"{ACTION}_{service}_Event": (
            f"service_msgs/ServiceEventInfo info\n"
            f"{ACTION}_{service}_Request[<=1] request\n{ACTION}_{service}_Response[<=1] response"
        )
        for service in ("SendGoal", "GetResult")
    },
    **{
        f"{ACTION}_{service}": (
            f"{ACTION}_{service}_Request request_message\n{ACTION}_{service}_Response response_message\n"
            f"{ACTION}_{service}_Event event_message"
        )
        for service in ("SendGoal", "GetResult")
    },
    ACTION: (
        f"{ACTION}_Goal goal\n{ACTION}_Result result\n{ACTION}_Feedback feedback\n"
        f"{ACTION}_SendGoal send_goal_service\n{ACTION}_GetResult get_result_service\n"
        f"{ACTION}_FeedbackMessage feedback_message"
    ),
}

# RIHS01 hashes of ROS 2 Jazzy's control_msgs 5.x, as rosbags computes them from the definitions
# above (test_rosbags_computes_these_hashes_from_jazzys_definitions). The ones marked * are also
# those of a rosidl build of Jazzy's control_msgs elsewhere (saahu27/aprs on GitHub,
# build/control_msgs/.../follow_joint_trajectory__description.c).
JAZZY_TYPE_HASHES = {
    "control_msgs/msg/JointJog": "RIHS01_ba249455a20f70168a1acb7bf43b776b72ff1f7eb5fc4cfea443f749e963c6e7",
    "control_msgs/msg/JointTrajectoryControllerState": (
        "RIHS01_51d8dd89cc624cbe9daaeeb4d80d6de9b86168ffdc3be41fefc0953e3c26e480"
    ),
    # *
    "control_msgs/msg/JointTolerance": "RIHS01_c254f9cece0f3b733017b6990fd46d1326e25242d6b8844398c97d9a88e7d648",
    "control_msgs/msg/JointComponentTolerance": (
        "RIHS01_739ea7566931944d33830fa10f1bf5e7a7fbdc3172bce7a7eaac642bd6e3ffa4"
    ),
    ACTION: "RIHS01_738ebcb7a2d7cfa42f9f1001cc99ce3a4383d1cfe508015d9be8485e4b1c66f6",
    f"{ACTION}_Goal": "RIHS01_8a9060704b269608f5a340934cc26e66869dd14bdac29e2e7fd9ec8b9882d205",
    f"{ACTION}_Result": "RIHS01_8002e99ed2c14c6faa522f2a93c26d744c5982f254f9e98ff9c6f19789bdb220",
    f"{ACTION}_Feedback": "RIHS01_3fd0aaecf71725121ae1ff7f01098a5e0da581e672be18a6b2c286cb43d96b49",
    f"{ACTION}_FeedbackMessage": "RIHS01_80398fcb9674a79081a9906e2ccf0c804dd7cb15e22e362e606ee87186beab71",
    f"{ACTION}_SendGoal": "RIHS01_b13789dddc325a7a962825c45e28c77d37237ec129dd0c34dc5994562938c57f",
    f"{ACTION}_SendGoal_Request": "RIHS01_179c93691f1f6d1d115881ff88c3917b7cc6eac2ba4bf56766cc7c4389e19ef1",
    f"{ACTION}_SendGoal_Response": "RIHS01_e6a48ba740ae254500129a877f0b071be8663a115da1a539b74599cc97921fbf",
    f"{ACTION}_SendGoal_Event": "RIHS01_906dd566308db02673c73c654f69bdd84738589629c1bc2841ddb49059ed1c6f",
    f"{ACTION}_GetResult": "RIHS01_e3ceb38e3e1867c8dc0f46014df26e90eb93422f27e9e97f936e07f94be4bc8b",
    f"{ACTION}_GetResult_Request": "RIHS01_ecf7ea8463d3beec7084bca75216d0b01b87b6e1e4e09679bb26093041efcbe9",
    f"{ACTION}_GetResult_Response": "RIHS01_08eefbaa146ce02ba45898d5e99160afd6c4c54a30d159aee0f2ca6035b1580f",
    f"{ACTION}_GetResult_Event": "RIHS01_43161a489e52daaa5bbc2fa74f73f1804d099574fcf8f819170807d75472662a",
}

JOINTS = ["joint_1", "joint_2", "joint_3"]


def definition_files() -> list[Path]:
    package = REPOSITORY / "interfaces" / "control_msgs"
    return sorted([*package.glob("msg/*.msg"), *package.glob("action/*.action")])


def rosbags_typestore():
    """Jazzy's typestore with the definitions above; ServiceEventInfo as rosidl reads it.

    rosidl reads `char` in a .msg file as uint8; rosbags' Jazzy typestore keeps it as char, which
    gives service_msgs/msg/ServiceEventInfo (char[16] client_gid), and so every service event, a
    type hash other than Jazzy's.
    """
    jazzy = get_typestore(Stores.ROS2_JAZZY)
    event_info = "service_msgs/msg/ServiceEventInfo"
    consts, fields = jazzy.fielddefs[event_info]
    store = get_typestore(Stores.EMPTY)
    store.register({name: fielddef for name, fielddef in jazzy.fielddefs.items() if name != event_info})

    def as_uint8(desc):  # char[16] -> uint8[16]
        kind, ((base, _), count) = desc
        return kind, ((base, ("uint8", 0)), count)

    fields = [(name, as_uint8(desc) if name == "client_gid" else desc) for name, desc in fields]
    store.register({event_info: (consts, fields)})
    types = {}
    for name, text in {**JAZZY_DEFINITIONS, **ACTION_DERIVED_DEFINITIONS}.items():
        # Parsed as a control_msgs/msg type, so that bare names (JointTolerance) resolve as rosidl
        # resolves them in an action: to control_msgs/msg/.
        ((_, fielddef),) = get_types_from_msg(text, "control_msgs/msg/Parsed").items()
        types[name] = fielddef
    store.register(types)
    return store


def test_rosbags_computes_these_hashes_from_jazzys_definitions():
    store = rosbags_typestore()
    assert store.hash_rihs01("service_msgs/msg/ServiceEventInfo") == (
        "RIHS01_41bcbbe07a75c9b52bc96bfd5c24d7f0fc0a08c0cb7921b3373c5732345a6f45"
    )
    assert {name: store.hash_rihs01(name) for name in JAZZY_TYPE_HASHES} == JAZZY_TYPE_HASHES


def test_the_interfaces_import_with_jazzys_fields_and_constants():
    assert list(JointJog.get_fields_and_field_types()) == [
        "header",
        "joint_names",
        "displacements",
        "velocities",
        "duration",
    ]
    assert list(JointTrajectoryControllerState.get_fields_and_field_types()) == [
        "header",
        "joint_names",
        "reference",
        "feedback",
        "error",
        "output",
        "multi_dof_joint_names",
        "multi_dof_reference",
        "multi_dof_feedback",
        "multi_dof_error",
        "multi_dof_output",
        "speed_scaling_factor",
    ]
    assert JointTolerance.get_fields_and_field_types() == {
        "name": "string",
        "position": "double",
        "velocity": "double",
        "acceleration": "double",
    }
    assert (JointComponentTolerance.X_AXIS, JointComponentTolerance.ROTATION) == (1, 5)
    assert list(FollowJointTrajectory.Goal.get_fields_and_field_types()) == [
        "trajectory",
        "multi_dof_trajectory",
        "path_tolerance",
        "component_path_tolerance",
        "goal_tolerance",
        "component_goal_tolerance",
        "goal_time_tolerance",
    ]
    result = FollowJointTrajectory.Result
    assert (result.SUCCESSFUL, result.INVALID_GOAL, result.GOAL_TOLERANCE_VIOLATED) == (0, -1, -5)
    assert "index" not in FollowJointTrajectory.Feedback.get_fields_and_field_types()  # added after Jazzy's 5.x
    # The C type support loads (rclpy imports it on first use).
    for interface in (JointJog, JointTrajectoryControllerState, FollowJointTrajectory, FollowJointTrajectory.Goal):
        check_for_type_support(interface)
        assert interface._TYPE_SUPPORT is not None


def test_the_venv_build_is_the_package_definition_and_installs_into_the_venv():
    if Path(sys.prefix).resolve() != PREFIX:
        pytest.skip(f"control_msgs comes from outside this environment ({control_msgs_msg.__file__})")
    for source in definition_files():
        installed = SHARE / source.parent.name / source.name
        assert installed.read_text() == source.read_text(), installed


def test_built_type_hashes_are_jazzys():
    built = {}
    for description in SHARE.glob("*/*.json"):
        for entry in json.loads(description.read_text())["type_hashes"]:
            if entry["type_name"] in JAZZY_TYPE_HASHES:
                built[entry["type_name"]] = entry["hash_string"]
    assert built == JAZZY_TYPE_HASHES


def joint_jog() -> JointJog:
    message = JointJog(joint_names=JOINTS, displacements=[0.01, -0.02, 1e-9], velocities=[0.5, 0.0, -1e300])
    message.header.stamp.sec, message.header.stamp.nanosec = 12, 345_000_000
    message.header.frame_id = "base_link"
    message.duration = 0.1
    return message


def controller_state() -> JointTrajectoryControllerState:
    message = JointTrajectoryControllerState(joint_names=JOINTS, speed_scaling_factor=0.75)
    message.header.stamp.sec = 7
    message.reference.positions = [0.1, 0.2, 0.3]
    message.feedback.positions = [0.1, 0.25, 0.29]
    message.error.positions = [0.0, -0.05, 0.01]
    message.output.velocities = [0.0, -0.5, 0.1]
    message.reference.time_from_start = Duration(sec=1, nanosec=500)
    return message


@pytest.mark.parametrize(
    ("make", "topic"),
    [(joint_jog, "servo/delta_joint_cmds"), (controller_state, "arm_controller/controller_state")],
)
def test_a_message_crosses_two_nodes_with_jazzys_type_hash(graph, make, topic):
    message = make()
    message_type = type(message)
    type_name = f"control_msgs/msg/{message_type.__name__}"
    publisher = graph.node("control_msgs_publisher").create_publisher(message_type, topic, 10)
    received = []
    subscriber = graph.node("control_msgs_subscriber")
    subscriber.create_subscription(message_type, topic, received.append, 10)
    graph.spin_until(lambda: publisher.get_subscription_count() > 0, 10.0, f"a subscription to {topic}")
    (info,) = subscriber.get_publishers_info_by_topic(f"/{topic}")
    assert (info.topic_type, str(info.topic_type_hash)) == (type_name, JAZZY_TYPE_HASHES[type_name])
    publisher.publish(message)
    graph.spin_until(lambda: received, 10.0, f"{type_name} on {topic}")
    assert received == [message]


def test_a_follow_joint_trajectory_goal_gets_its_result(graph):
    server_node = graph.node("fjt_server")
    client_node = graph.node("fjt_client")
    executed = []

    def execute(goal_handle):
        goal = goal_handle.request
        executed.append(goal)
        feedback = FollowJointTrajectory.Feedback(joint_names=goal.trajectory.joint_names)
        feedback.desired = goal.trajectory.points[-1]
        goal_handle.publish_feedback(feedback)
        goal_handle.succeed()
        return FollowJointTrajectory.Result(
            error_code=FollowJointTrajectory.Result.SUCCESSFUL, error_string=f"{len(goal.trajectory.points)} points"
        )

    server = ActionServer(server_node, FollowJointTrajectory, "arm_controller/follow_joint_trajectory", execute)
    client = ActionClient(client_node, FollowJointTrajectory, "arm_controller/follow_joint_trajectory")
    try:
        graph.spin_until(client.server_is_ready, 10.0, "the FollowJointTrajectory action server")
        goal = FollowJointTrajectory.Goal()
        goal.trajectory.joint_names = JOINTS
        goal.trajectory.points = [
            JointTrajectoryPoint(positions=[0.0, 0.0, 0.0], time_from_start=Duration(sec=0)),
            JointTrajectoryPoint(positions=[0.1, -0.2, 0.3], time_from_start=Duration(sec=1)),
        ]
        goal.goal_tolerance = [JointTolerance(name=name, position=1e-3) for name in JOINTS]
        goal.component_goal_tolerance = [
            JointComponentTolerance(joint_name="base", component=JointComponentTolerance.TRANSLATION, position=0.01)
        ]
        goal.goal_time_tolerance = Duration(nanosec=500_000_000)
        feedback = []
        sent = client.send_goal_async(goal, feedback_callback=feedback.append)
        graph.spin_until(sent.done, 10.0, "the goal to be accepted")
        goal_handle = sent.result()
        assert goal_handle.accepted
        got = goal_handle.get_result_async()
        graph.spin_until(got.done, 10.0, "the result")
        result = got.result().result
        assert (result.error_code, result.error_string) == (FollowJointTrajectory.Result.SUCCESSFUL, "2 points")
        assert executed == [goal]
        graph.spin_until(lambda: feedback, 10.0, "the feedback")
        assert list(feedback[0].feedback.desired.positions) == [0.1, -0.2, 0.3]
        (info,) = client_node.get_publishers_info_by_topic("/arm_controller/follow_joint_trajectory/_action/feedback")
        assert (info.topic_type, str(info.topic_type_hash)) == (
            f"{ACTION}_FeedbackMessage",
            JAZZY_TYPE_HASHES[f"{ACTION}_FeedbackMessage"],
        )
    finally:
        client.destroy()
        server.destroy()
