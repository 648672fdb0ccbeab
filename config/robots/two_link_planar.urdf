<?xml version="1.0"?>
<!-- The two-link planar arm of the CMU 15-780 notes: l1 = l2 = 1 m, m1 = m2 = 1 kg point masses
     at the elbow and at the tip, gravity g along -y of the arm's plane.
     The notes' plane (x, y) is put upright: arm_base is base_link rotated by +pi/2 about x,
     so the notes' x is the world's x, the notes' y is the world's z (up, REP 103) and the
     joint axes are the arm's z. Each link's mass sits at its far end with zero rotational
     inertia, so pinocchio's dynamics equal the notes' H, C, G.
     Limits are not in the notes: joints turn freely within +-pi, at up to 10 rad/s and 100 N m. -->
<robot name="two_link_planar">
  <!-- Visuals: each link a rod along its 1 m segment, each point mass a ball; drawing only. -->
  <!-- Collisions: the same primitives as the visuals, for collision checks against the world
       (control_core/planning); they leave the kinematic and inertial model unchanged. -->
  <material name="link_blue"><color rgba="0.2 0.4 0.9 1.0"/></material>
  <material name="mass_red"><color rgba="0.85 0.15 0.1 1.0"/></material>
  <link name="base_link"/>
  <joint name="arm_base_joint" type="fixed">
    <parent link="base_link"/>
    <child link="arm_base"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
  </joint>
  <link name="arm_base"/>
  <joint name="joint_1" type="revolute">
    <parent link="arm_base"/>
    <child link="link_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" velocity="10.0" effort="100.0"/>
  </joint>
  <link name="link_1">
    <inertial>
      <origin xyz="1 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="1.0"/></geometry>
      <material name="link_blue"/>
    </visual>
    <collision>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="1.0"/></geometry>
    </collision>
    <visual>
      <origin xyz="1 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
      <material name="mass_red"/>
    </visual>
    <collision>
      <origin xyz="1 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
  </link>
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" velocity="10.0" effort="100.0"/>
  </joint>
  <link name="link_2">
    <inertial>
      <origin xyz="1 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="1.0"/></geometry>
      <material name="link_blue"/>
    </visual>
    <collision>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="1.0"/></geometry>
    </collision>
    <visual>
      <origin xyz="1 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
      <material name="mass_red"/>
    </visual>
    <collision>
      <origin xyz="1 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="link_2"/>
    <child link="tip"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
