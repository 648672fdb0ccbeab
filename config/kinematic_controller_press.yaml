# kinematic_controller pressing on the kr5_table with 10 N and sliding (notes 001, hybrid force/position):
# z of base_link force-controlled by a PI loop, x, y and the orientation following `reference`.
# The force is the one the table exerts on the tool (f_z = +10 N for a 10 N press downward):
#   ros2 topic pub --once wrench_reference geometry_msgs/WrenchStamped \
#     "{header: {frame_id: base_link}, wrench: {force: {z: 10.0}}}"
# The sim's wrist sensor publishes `wrench`; robot_sim with world kr5_table gives the contact.
kinematic_controller:
  ros__parameters:
    robot: kuka_kr5
    end_effector_frame: tool0
    task: pose
    gain: 20.0                   # [1/s] fast position tracking: the force loop sits on top of it
    output_interface: velocity
    force_control: hybrid        # none | admittance | hybrid | impedance
    control.frame.id: base_link  # the task frame of the per-axis arrays x, y, z, rx, ry, rz
    hybrid.selected_axes: [false, false, true, false, false, false]
    hybrid.proportional_gain: [0.002, 0.002, 0.002, 0.02, 0.02, 0.02]  # [m/s per N, rad/s per N m]
    hybrid.integral_gain: [0.01, 0.01, 0.01, 0.1, 0.1, 0.1]            # [m/s per N s, rad/s per N m s]
    hybrid.max_velocity: [0.02, 0.02, 0.02, 0.2, 0.2, 0.2]           # [m/s, rad/s] the approach speed
    wrench_timeout: 0.1          # [s] of the joint_states stamps
