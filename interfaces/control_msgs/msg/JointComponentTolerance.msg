# control_msgs/msg/JointComponentTolerance as ROS 2 Jazzy's control_msgs 5.x defines it:
# JointTolerance with a component field, for joints with several degrees of freedom (one
# tolerance per joint and component).
# X_AXIS, Y_AXIS, Z_AXIS: the tolerance applies to that axis only; TRANSLATION: to the
# Euclidean distance (meters, meters/sec, meters/sec^2); Z_AXIS only for floating joints.
# ROTATION: radians, radians/sec and radians/sec^2, between the quaternions.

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
