"""Shared parts of kinematic_control: the robot model, references, ROS conversions."""
