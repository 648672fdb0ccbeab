from glob import glob

from setuptools import find_packages, setup

PACKAGE = "kinematic_control"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*", "benchmarks", "benchmarks.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
        (f"share/{PACKAGE}/config/containers", glob("config/containers/*.yaml")),
        (f"share/{PACKAGE}/config/drives", glob("config/drives/*.yaml")),
        (f"share/{PACKAGE}/config/worlds", glob("config/worlds/*.yaml")),
        (f"share/{PACKAGE}/config/robots", glob("config/robots/*.urdf") + glob("config/robots/*.srdf")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="kinematic_control developers",
    maintainer_email="kinematic-control@example.com",
    description="Task-space kinematic control of robot arms with a simulated robot, in ROS 2.",
    license="Apache-2.0",
    python_requires=">=3.10",
    entry_points={
        "console_scripts": [
            "robot_sim = robot_sim.node:main",
            "kinematic_controller = kinematic_controller.node:main",
            "lqr_controller = joint_controllers.lqr_node:main",
            "constant_pose_publisher = task_publishers.constant_pose:main",
            "circle_publisher = task_publishers.circle:main",
            "lemniscate_publisher = task_publishers.lemniscate:main",
            "waypoints_publisher = task_publishers.waypoints:main",
            "joint_trajectory_publisher = task_publishers.joint_trajectory:main",
            "joint_trajectory_controller = joint_controllers.trajectory_server:main",
            "bag_record = graph_tools.recording.bag_record:main",
            "bag_play = graph_tools.recording.bag_play:main",
            "plot_run = graph_tools.plots.plot_run:main",
            "region_of_attraction = graph_tools.plots.region_of_attraction:main",
            "swing_up_plot = graph_tools.plots.swing_up_plot:main",
            "bag_repair = graph_tools.recording.bag_repair:main",
            "live_view = graph_tools.views.live_view:main",
            "bag_view = graph_tools.views.bag_view:main",
            "cspace_plot = graph_tools.plots.cspace_plot:main",
            "path_planner = path_planning.node:main",
            "path_tracking_plot = graph_tools.plots.path_tracking_plot:main",
            "node_container = graph_tools.container:main",
        ],
    },
)
