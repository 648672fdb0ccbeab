"""Speed benchmarks of kinematic_control: `make bench` (python -m benchmarks).

They measure speed and are not tests: pytest never collects them (testpaths = test).
Each module runs alone too, e.g. `python -m benchmarks.control_cycle`.

Importing the package isolates ROS first (localhost discovery and a ROS_DOMAIN_ID of this
process's own), so every benchmark process is isolated before rclpy is initialized.
"""

from graph_tools.isolation import isolate_ros

DOMAIN_ID = isolate_ros()
