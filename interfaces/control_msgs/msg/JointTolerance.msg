# control_msgs/msg/JointTolerance as ROS 2 Jazzy's control_msgs 5.x defines it.
# The tolerances specify the amount the position, velocity, and accelerations can vary from the
# setpoints. Two special values:
#  * 0 - The tolerance is unspecified and will remain at whatever the default is
#  * -1 - The tolerance is "erased": the joint is allowed to move without restriction.

string name
float64 position  # in radians or meters (for a revolute or prismatic joint, respectively)
float64 velocity  # in rad/sec or m/sec
float64 acceleration  # in rad/sec^2 or m/sec^2
