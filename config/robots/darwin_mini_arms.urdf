<?xml version="1.0"?>
<!-- The two arms of UAIBot 1.2.7's Darwin Mini (uaibot/robot/robot.py create_darwin_mini,
     uaibot/robot/_create_darwin_mini_arm.py), torso and legs fixed, as one model: Example 3 of
     the course notes (000), two arms carrying a ball.

     Naming. UAIBot's group is [__arm_left, __arm_right, legs, head, chest]; the course calls
     list_of_objects[0] (uaibot's "__arm_left") right_arm, D, and list_of_objects[1] (uaibot's
     "__arm_right") left_arm, E. This file uses the course's names: left_* is the course's E =
     list_of_objects[1], right_* its D = list_of_objects[0].

     Joint order. pinocchio numbers the joints depth first in the tree's order (the left arm's
     branch, then the right's; test/test_darwin_mini.py checks it), so
     q = [left_joint_1..3, right_joint_1..3] = [q_E; q_D], the notes' q.

     Bases (world to DH frame 0 of each arm, the robot at the identity; htm_base_0 is the
     identity), computed as uaibot does, with its 3.14 for pi and 3.14/2 for pi/2:
       right (D): trn([0, 0, -0.18]) trn([0, 0.14, 1]) rotx(-3.14/2)
                  = Trans(0, 0.14, 0.82) Rx(-1.57)
       left (E):  trn([0, 0, -0.18]) rotz(3.14) trn([0, 0.14, 1]) rotx(-3.14/2)
                  = Trans(-0.14 sin 3.14, 0.14 cos 3.14, 0.82) Rz(3.14) Rx(-1.57)
     written as the fixed joints *_arm_base_joint (URDF rpy = Rz(yaw) Ry(pitch) Rx(roll)), the
     translations as the float64 numbers uaibot gets (0.8200000000000001 = -0.18 + 1).

     Kinematics of each arm: standard DH, A_i = Rz(q_i) Tz(d_i) Rx(alpha_i) Tx(a_i), uaibot's
     (d, alpha, a) = (0.08, pi/2, 0.05), (0, 0, 0.18), (0, 0, 0.23), pi/2 here being numpy's
     (np.pi / 2), no joint offsets. As in kuka_kr5.urdf, joint i is a revolute joint about z of
     DH frame i-1 and the fixed part Tz(d_i) Rx(alpha_i) Tx(a_i) = Trans(a_i, 0, d_i) Rx(alpha_i)
     is the origin of joint i+1 (xyz="a_i 0 d_i" rpy="alpha_i 0 0"), and of the fixed joint to
     the hand for i = 3. left_hand and right_hand are DH frame 3, uaibot's end-effector
     (htm_n_eef is the identity).
     Position limits: uaibot's [-180, 180] deg, times pi/180.

     Not in uaibot (it has no dynamics), ESTIMATES so that the simulator's drive and effort
     interfaces work, not data of the robot: velocity limits 11.94 rad/s, the no-load speed of
     the ROBOTIS XL-320 servos of a Darwin Mini (114 rpm at 7.4 V); effort limits 10 N m, about
     three times the largest gravity torque of the masses below; masses 0.5, 0.8, 0.6 kg for
     links 1, 2, 3 (uaibot's model is an oversized Darwin Mini, arm reach 0.41 m), each a solid
     cylinder of radius 0.03 m along its segment (joint i's origin to joint i+1's, to the hand
     for link 3) with its centre of mass in the middle: across m (3 r^2 + L^2) / 12, along
     m r^2 / 2; link 1's cylinder is tilted by atan(0.05 / 0.08) about y to lie along its
     segment. No joint damping, friction or rotor inertia. -->
<robot name="darwin_mini_arms">
  <!-- Visuals: each arm link the cylinder of its inertia below, a torso box between the shoulders; drawing only. -->
  <!-- Collisions: the same primitives as the visuals, for collision checks against the world
       (control_core/planning); they leave the kinematic and inertial model unchanged. -->
  <material name="darwin_blue"><color rgba="0.15 0.35 0.8 1.0"/></material>
  <material name="darwin_grey"><color rgba="0.35 0.35 0.35 1.0"/></material>
  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.72" rpy="0 0 0"/>
      <geometry><box size="0.12 0.2 0.2"/></geometry>
      <material name="darwin_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.72" rpy="0 0 0"/>
      <geometry><box size="0.12 0.2 0.2"/></geometry>
    </collision>
  </link>
  <!-- left arm: the course's left_arm, E = uaibot's list_of_objects[1] ("__arm_right") -->
  <joint name="left_arm_base_joint" type="fixed">
    <parent link="base_link"/>
    <child link="left_arm_base"/>
    <origin xyz="-0.00022297140830815598 -0.13999982244185555 0.8200000000000001" rpy="-1.57 0 3.14"/>
  </joint>
  <link name="left_arm_base"/>
  <joint name="left_joint_1" type="revolute">
    <parent link="left_arm_base"/>
    <child link="left_link_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" velocity="11.938052083641214" effort="10.0"/>
  </joint>
  <link name="left_link_1">
    <!-- solid cylinder r 0.03 m, length 0.0943 m along the segment -->
    <inertial>
      <origin xyz="0.025 0 0.04" rpy="0 0.5585993153435624 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000483333" ixy="0" ixz="0" iyy="0.000483333" iyz="0" izz="0.000225"/>
    </inertial>
    <visual>
      <origin xyz="0.025 0 0.04" rpy="0 0.5585993153435624 0"/>
      <geometry><cylinder radius="0.03" length="0.0943"/></geometry>
      <material name="darwin_blue"/>
    </visual>
    <collision>
      <origin xyz="0.025 0 0.04" rpy="0 0.5585993153435624 0"/>
      <geometry><cylinder radius="0.03" length="0.0943"/></geometry>
    </collision>
  </link>
  <joint name="left_joint_2" type="revolute">
    <parent link="left_link_1"/>
    <child link="left_link_2"/>
    <origin xyz="0.05 0 0.08" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" velocity="11.938052083641214" effort="10.0"/>
  </joint>
  <link name="left_link_2">
    <!-- solid cylinder r 0.03 m, length 0.18 m along x -->
    <inertial>
      <origin xyz="0.09 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.00036" ixy="0" ixz="0" iyy="0.00234" iyz="0" izz="0.00234"/>
    </inertial>
    <visual>
      <origin xyz="0.09 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.18"/></geometry>
      <material name="darwin_blue"/>
    </visual>
    <collision>
      <origin xyz="0.09 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.18"/></geometry>
    </collision>
  </link>
  <joint name="left_joint_3" type="revolute">
    <parent link="left_link_2"/>
    <child link="left_link_3"/>
    <origin xyz="0.18 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" velocity="11.938052083641214" effort="10.0"/>
  </joint>
  <link name="left_link_3">
    <!-- solid cylinder r 0.03 m, length 0.23 m along x -->
    <inertial>
      <origin xyz="0.115 0 0" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00027" ixy="0" ixz="0" iyy="0.00278" iyz="0" izz="0.00278"/>
    </inertial>
    <visual>
      <origin xyz="0.115 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.23"/></geometry>
      <material name="darwin_blue"/>
    </visual>
    <collision>
      <origin xyz="0.115 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.23"/></geometry>
    </collision>
  </link>
  <joint name="left_hand_joint" type="fixed">
    <parent link="left_link_3"/>
    <child link="left_hand"/>
    <origin xyz="0.23 0 0" rpy="0 0 0"/>
  </joint>
  <link name="left_hand"/>
  <!-- right arm: the course's right_arm, D = uaibot's list_of_objects[0] ("__arm_left") -->
  <joint name="right_arm_base_joint" type="fixed">
    <parent link="base_link"/>
    <child link="right_arm_base"/>
    <origin xyz="0 0.14 0.8200000000000001" rpy="-1.57 0 0"/>
  </joint>
  <link name="right_arm_base"/>
  <joint name="right_joint_1" type="revolute">
    <parent link="right_arm_base"/>
    <child link="right_link_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" velocity="11.938052083641214" effort="10.0"/>
  </joint>
  <link name="right_link_1">
    <!-- solid cylinder r 0.03 m, length 0.0943 m along the segment -->
    <inertial>
      <origin xyz="0.025 0 0.04" rpy="0 0.5585993153435624 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000483333" ixy="0" ixz="0" iyy="0.000483333" iyz="0" izz="0.000225"/>
    </inertial>
    <visual>
      <origin xyz="0.025 0 0.04" rpy="0 0.5585993153435624 0"/>
      <geometry><cylinder radius="0.03" length="0.0943"/></geometry>
      <material name="darwin_blue"/>
    </visual>
    <collision>
      <origin xyz="0.025 0 0.04" rpy="0 0.5585993153435624 0"/>
      <geometry><cylinder radius="0.03" length="0.0943"/></geometry>
    </collision>
  </link>
  <joint name="right_joint_2" type="revolute">
    <parent link="right_link_1"/>
    <child link="right_link_2"/>
    <origin xyz="0.05 0 0.08" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" velocity="11.938052083641214" effort="10.0"/>
  </joint>
  <link name="right_link_2">
    <!-- solid cylinder r 0.03 m, length 0.18 m along x -->
    <inertial>
      <origin xyz="0.09 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.00036" ixy="0" ixz="0" iyy="0.00234" iyz="0" izz="0.00234"/>
    </inertial>
    <visual>
      <origin xyz="0.09 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.18"/></geometry>
      <material name="darwin_blue"/>
    </visual>
    <collision>
      <origin xyz="0.09 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.18"/></geometry>
    </collision>
  </link>
  <joint name="right_joint_3" type="revolute">
    <parent link="right_link_2"/>
    <child link="right_link_3"/>
    <origin xyz="0.18 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" velocity="11.938052083641214" effort="10.0"/>
  </joint>
  <link name="right_link_3">
    <!-- solid cylinder r 0.03 m, length 0.23 m along x -->
    <inertial>
      <origin xyz="0.115 0 0" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00027" ixy="0" ixz="0" iyy="0.00278" iyz="0" izz="0.00278"/>
    </inertial>
    <visual>
      <origin xyz="0.115 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.23"/></geometry>
      <material name="darwin_blue"/>
    </visual>
    <collision>
      <origin xyz="0.115 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.23"/></geometry>
    </collision>
  </link>
  <joint name="right_hand_joint" type="fixed">
    <parent link="right_link_3"/>
    <child link="right_hand"/>
    <origin xyz="0.23 0 0" rpy="0 0 0"/>
  </joint>
  <link name="right_hand"/>
</robot>
