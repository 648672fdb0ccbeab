<?xml version="1.0"?>
<!-- kuka_kr5 holding a peg (notes 001, the peg-in-hole of hybrid force/position control): kuka_kr5.urdf
     with its probe ball replaced by a cylindrical peg on tool0 and a frame peg_tip at the peg's end;
     everything else, inertias included, is kuka_kr5's (test/test_peg_in_hole.py holds it).
     KUKA KR5 R850 (KR 5 sixx R850) as UAIBot 1.2.7 models it (uaibot/robot/_create_kuka_kr5.py).
     Kinematics: standard DH, A_i = Rz(q_i) Tz(d_i) Rx(alpha_i) Tx(a_i), with UAIBot's own numbers
     (it writes pi/2 as 1.570). Joint i is a revolute joint about z of DH frame i-1; the fixed part
     Tz(d_i) Rx(alpha_i) Tx(a_i) = Trans(a_i, 0, d_i) Rx(alpha_i) is the origin of joint i+1
     (xyz="a_i 0 d_i" rpy="alpha_i 0 0"), and of the fixed joint to tool0 for i = 6.
     base_link is DH frame 0 (UAIBot's htm_base and htm_base_0 are the identity); tool0 is
     DH frame 6, UAIBot's end-effector (htm_n_eef is the identity).
     Position limits: UAIBot's, in degrees [-170,170], [-190,45], [-209,75], [-190,190], [-120,120],
     [-358,358], converted with pi/180.
     Velocity limits: the KR 5 sixx R850 data sheet axis speeds 375, 300, 375, 410, 410, 660 deg/s.

     Dynamics (UAIBot has none; everything below is an ESTIMATE, not KUKA data):
     Masses: the data sheet gives only the total, about 29 kg including the fixed base; KUKA
     publishes no per-link split. The split here is by volume: each body is a simple solid
     sized like the link (listed at each link), all with one density 1244 kg/m^3 chosen so
     that the bodies sum to 29 kg: base (fixed, box 0.20 x 0.20 x 0.10 m, 4.97 kg, not modelled
     since it never moves) + link_1 10.86 + link_2 5.45 + link_3 2.69 + link_4 3.96 + link_5 0.79
     + link_6 0.28 kg = 29.00 kg (24.03 kg moving). link_i is the body that turns with joint i;
     its segment runs from joint i's origin to joint i+1's (to tool0 for link_6), and its centre
     of mass is the middle of that segment (link_5's segment has zero length: the wrist centre).
     Inertias: of the solid shapes about their centres of mass (cylinder: m r^2 / 2 about its
     axis, m (3 r^2 + L^2) / 12 across; box: m (b^2 + c^2) / 12), axes along the link frame
     except link_1, whose cylinder is tilted by atan(0.075 / 0.335) about y to lie along its
     segment.
     Joint <dynamics>: viscous damping [N m s / rad] and Coulomb friction [N m] at the joint,
     small estimated values (larger for the main axes), not identified on a robot.
     Reflected rotor inertia (armature, added to H's diagonal): J_m N^2 per joint, in Drake's URDF
     extension (drake:rotor_inertia J_m [kg m^2], drake:gear_ratio N). N = 5000 rpm (an assumed
     servo top speed) / the data sheet axis speed, rounded: 80, 100, 80, 73, 73, 45; J_m typical
     of 400 W (A1-A3, 4e-5 kg m^2) and 100-200 W (A4-A6, 1e-5 kg m^2) AC servo motors. It gives
     0.26, 0.40, 0.26, 0.053, 0.053, 0.020 kg m^2: on the wrist this dominates the links' own
     inertia (link_6 alone has 1.3e-4 kg m^2 about A6), as on real geared robots.
     Effort limits: UAIBot gives none; the values are estimates of the drives' peak torques [N m].
     They stand: the gravity torques of the masses above reach at most 25.4 % of them over the
     joint ranges (A2: 50.9 of 200 N m; A3: 13.5 %), 46 % with the rated 5 kg payload at tool0
     (checked over random configurations in test/test_dynamics.py). -->
<robot name="kuka_kr5_peg" xmlns:drake="http://drake.mit.edu">
  <!-- Visuals: the solids of the inertias below (and the fixed base's box), KUKA orange; drawing only. -->
  <!-- Collisions: the same primitives as the visuals, for collision checks against the world
       (control_core/planning); they leave the kinematic and inertial model unchanged. -->
  <material name="kuka_orange"><color rgba="1.0 0.4 0.0 1.0"/></material>
  <material name="kuka_grey"><color rgba="0.3 0.3 0.3 1.0"/></material>
  <link name="base_link">
    <visual>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><box size="0.2 0.2 0.1"/></geometry>
      <material name="kuka_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><box size="0.2 0.2 0.1"/></geometry>
    </collision>
  </link>
  <joint name="joint_a1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" velocity="6.544984694978735" effort="200"/>
    <dynamics damping="1.0" friction="1.5"/>
  </joint>
  <link name="link_1">
    <!-- solid cylinder r 0.09 m, length 0.3433 m along the segment -->
    <inertial>
      <origin xyz="0.0375 0 0.1675" rpy="0 0.22024872339068896 0"/>
      <mass value="10.86"/>
      <inertia ixx="0.128646" ixy="0" ixz="0" iyy="0.128646" iyz="0" izz="0.043983"/>
    </inertial>
    <visual>
      <origin xyz="0.0375 0 0.1675" rpy="0 0.22024872339068896 0"/>
      <geometry><cylinder radius="0.09" length="0.3433"/></geometry>
      <material name="kuka_orange"/>
    </visual>
    <collision>
      <origin xyz="0.0375 0 0.1675" rpy="0 0.22024872339068896 0"/>
      <geometry><cylinder radius="0.09" length="0.3433"/></geometry>
    </collision>
  </link>
  <joint name="joint_a2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.075 0 0.335" rpy="-1.57 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.3161255787892263" upper="0.7853981633974483" velocity="5.235987755982989" effort="200"/>
    <dynamics damping="1.0" friction="1.5"/>
  </joint>
  <link name="link_2">
    <!-- box 0.365 x 0.10 x 0.12 m (x along the segment, z the A2 axis) -->
    <inertial>
      <origin xyz="0.1825 0 0" rpy="0 0 0"/>
      <mass value="5.45"/>
      <inertia ixx="0.0110817" ixy="0" ixz="0" iyy="0.0670464" iyz="0" izz="0.065048"/>
    </inertial>
    <visual>
      <origin xyz="0.1825 0 0" rpy="0 0 0"/>
      <geometry><box size="0.365 0.1 0.12"/></geometry>
      <material name="kuka_orange"/>
    </visual>
    <collision>
      <origin xyz="0.1825 0 0" rpy="0 0 0"/>
      <geometry><box size="0.365 0.1 0.12"/></geometry>
    </collision>
  </link>
  <joint name="joint_a3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0.365 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.6477381366681487" upper="1.3089969389957472" velocity="6.544984694978735" effort="100"/>
    <dynamics damping="0.5" friction="1.0"/>
  </joint>
  <link name="link_3">
    <!-- box 0.15 x 0.12 x 0.12 m (elbow housing) -->
    <inertial>
      <origin xyz="0.045 0 0" rpy="0 0 0"/>
      <mass value="2.69"/>
      <inertia ixx="0.006456" ixy="0" ixz="0" iyy="0.00827175" iyz="0" izz="0.00827175"/>
    </inertial>
    <visual>
      <origin xyz="0.045 0 0" rpy="0 0 0"/>
      <geometry><box size="0.15 0.12 0.12"/></geometry>
      <material name="kuka_orange"/>
    </visual>
    <collision>
      <origin xyz="0.045 0 0" rpy="0 0 0"/>
      <geometry><box size="0.15 0.12 0.12"/></geometry>
    </collision>
  </link>
  <joint name="joint_a4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0.09 0 0" rpy="1.57 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.3161255787892263" upper="3.3161255787892263" velocity="7.155849933176751" effort="30"/>
    <dynamics damping="0.1" friction="0.3"/>
  </joint>
  <link name="link_4">
    <!-- solid cylinder r 0.05 m, length 0.405 m (forearm, along the A4 axis) -->
    <inertial>
      <origin xyz="0 0 -0.2025" rpy="0 0 0"/>
      <mass value="3.96"/>
      <inertia ixx="0.0566033" ixy="0" ixz="0" iyy="0.0566033" iyz="0" izz="0.00495"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.2025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.405"/></geometry>
      <material name="kuka_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.2025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.405"/></geometry>
    </collision>
  </link>
  <joint name="joint_a5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0 0 -0.405" rpy="-1.57 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" velocity="7.155849933176751" effort="30"/>
    <dynamics damping="0.1" friction="0.3"/>
  </joint>
  <link name="link_5">
    <!-- solid cylinder r 0.045 m, length 0.10 m along the A5 axis (wrist housing) -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.79"/>
      <inertia ixx="0.00105827" ixy="0" ixz="0" iyy="0.00105827" iyz="0" izz="0.000799875"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.1"/></geometry>
      <material name="kuka_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="joint_a6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0 0 0" rpy="-1.57 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2482787221397" upper="6.2482787221397" velocity="11.519173063162574" effort="20"/>
    <dynamics damping="0.05" friction="0.2"/>
  </joint>
  <link name="link_6">
    <!-- solid cylinder r 0.03 m, length 0.08 m along the A6 axis (flange) -->
    <inertial>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <mass value="0.28"/>
      <inertia ixx="0.000212333" ixy="0" ixz="0" iyy="0.000212333" iyz="0" izz="0.000126"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.08"/></geometry>
      <material name="kuka_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.08"/></geometry>
    </collision>
  </link>
  <joint name="tool0_joint" type="fixed">
    <parent link="link_6"/>
    <child link="tool0"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
  </joint>
  <link name="tool0">
    <!-- the tool: a peg, a solid cylinder r 0.01 m (20 mm across), 0.06 m long, along tool0's z
         from the flange face; no mass (the sensor reads the environment's wrench alone, and the
         inertias are kuka_kr5's) -->
    <visual>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.01" length="0.06"/></geometry>
      <material name="kuka_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.01" length="0.06"/></geometry>
    </collision>
  </link>
  <joint name="peg_tip_joint" type="fixed">
    <parent link="tool0"/>
    <child link="peg_tip"/>
    <origin xyz="0 0 0.06" rpy="0 0 0"/>
  </joint>
  <!-- the centre of the peg's end face, tool0's axes: the task frame's origin for an insertion -->
  <link name="peg_tip"/>
  <transmission name="joint_a1_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_a1"/>
    <actuator name="joint_a1_motor">
      <drake:rotor_inertia value="4e-05"/>
      <drake:gear_ratio value="80"/>
    </actuator>
  </transmission>
  <transmission name="joint_a2_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_a2"/>
    <actuator name="joint_a2_motor">
      <drake:rotor_inertia value="4e-05"/>
      <drake:gear_ratio value="100"/>
    </actuator>
  </transmission>
  <transmission name="joint_a3_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_a3"/>
    <actuator name="joint_a3_motor">
      <drake:rotor_inertia value="4e-05"/>
      <drake:gear_ratio value="80"/>
    </actuator>
  </transmission>
  <transmission name="joint_a4_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_a4"/>
    <actuator name="joint_a4_motor">
      <drake:rotor_inertia value="1e-05"/>
      <drake:gear_ratio value="73"/>
    </actuator>
  </transmission>
  <transmission name="joint_a5_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_a5"/>
    <actuator name="joint_a5_motor">
      <drake:rotor_inertia value="1e-05"/>
      <drake:gear_ratio value="73"/>
    </actuator>
  </transmission>
  <transmission name="joint_a6_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_a6"/>
    <actuator name="joint_a6_motor">
      <drake:rotor_inertia value="1e-05"/>
      <drake:gear_ratio value="45"/>
    </actuator>
  </transmission>
</robot>
