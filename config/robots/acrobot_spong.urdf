<?xml version="1.0"?>
<!-- The acrobot of Spong, "Swing up control of the acrobot" (ICRA 1994), with the parameters of
     Drake's acrobot example (examples/acrobot): m1 = m2 = 1 kg, l1 = 1 m, l2 = 2 m, centres of mass
     at lc1 = 0.5 m and lc2 = 1 m along the links, inertias about them Ic1 = 0.083 and
     Ic2 = 0.33 kg m^2 (about the joint axis z; a thin rod has the same about y and none about x),
     viscous damping b1 = b2 = 0.1 N m s/rad at both joints (URDF <dynamics damping>), g = 9.81.
     Drake measures theta_1 from hanging down; here theta_1 = theta_1(Drake) - pi/2.
     The arm's plane is put upright as in two_link_planar: arm_base is base_link rotated by +pi/2
     about x, so the joint axes are the arm's z, gravity acts along the arm's -y, q_1 is measured
     from the horizontal x axis (hanging straight down: q = (-pi/2, 0); upright: q = (pi/2, 0))
     and q_2 is the elbow's angle relative to link 1.
     Passive joint: joint_1 has effort limit 0 (no motor can push it); the simulator applies no
     torque there and counts every command that asks for one. joint_2 is the only actuated joint.
     Limits: the joints turn freely (revolute with +-100 rad, about 16 turns each way; pinocchio's
     continuous joints would need nq != nv, which the package does not support), at up to 50 rad/s;
     |tau_2| <= 20 N m, the saturation of Drake's acrobot swing-up example. -->
<robot name="acrobot_spong">
  <material name="link_blue"><color rgba="0.2 0.4 0.9 1.0"/></material>
  <material name="mass_red"><color rgba="0.85 0.15 0.1 1.0"/></material>
  <link name="base_link"/>
  <joint name="arm_base_joint" type="fixed">
    <parent link="base_link"/>
    <child link="arm_base"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
  </joint>
  <link name="arm_base"/>
  <!-- The shoulder is passive: effort limit 0, no motor. -->
  <joint name="joint_1" type="revolute">
    <parent link="arm_base"/>
    <child link="link_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-100" upper="100" velocity="50.0" effort="0"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>
  <link name="link_1">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.083" iyz="0" izz="0.083"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="1.0"/></geometry>
      <material name="link_blue"/>
    </visual>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
      <material name="mass_red"/>
    </visual>
  </link>
  <!-- The elbow carries the one motor, |tau_2| <= 20 N m. -->
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-100" upper="100" velocity="50.0" effort="20.0"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>
  <link name="link_2">
    <inertial>
      <origin xyz="1.0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.33" iyz="0" izz="0.33"/>
    </inertial>
    <visual>
      <origin xyz="1.0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="2.0"/></geometry>
      <material name="link_blue"/>
    </visual>
    <visual>
      <origin xyz="1.0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
      <material name="mass_red"/>
    </visual>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="link_2"/>
    <child link="tip"/>
    <origin xyz="2.0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
