<?xml version="1.0"?>
<!-- KUKA KR5 R850 (KR 5 sixx R850) as UAIBot 1.2.7 models it (uaibot/robot/_create_kuka_kr5.py).
     Kinematics: standard DH, A_i = Rz(q_i) Tz(d_i) Rx(alpha_i) Tx(a_i), with UAIBot's own numbers
     (it writes pi/2 as 1.570). Joint i is a revolute joint about z of DH frame i-1; the fixed part
     Tz(d_i) Rx(alpha_i) Tx(a_i) = Trans(a_i, 0, d_i) Rx(alpha_i) is the origin of joint i+1
     (xyz="a_i 0 d_i" rpy="alpha_i 0 0"), and of the fixed joint to tool0 for i = 6.
     base_link is DH frame 0 (UAIBot's htm_base and htm_base_0 are the identity); tool0 is
     DH frame 6, UAIBot's end-effector (htm_n_eef is the identity).
     Position limits: UAIBot's, in degrees [-170,170], [-190,45], [-209,75], [-190,190], [-120,120],
     [-358,358], converted with pi/180.
     Velocity limits: the KR 5 sixx R850 data sheet axis speeds 375, 300, 375, 410, 410, 660 deg/s.
     Effort limits: UAIBot gives none; the values here are estimates of the drives' peak torques
     [N m], to be replaced by the dynamics model's figures. -->
<robot name="kuka_kr5">
  <link name="base_link"/>
  <joint name="joint_a1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" velocity="6.544984694978735" effort="200"/>
  </joint>
  <link name="link_1"/>
  <joint name="joint_a2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.075 0 0.335" rpy="-1.57 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.3161255787892263" upper="0.7853981633974483" velocity="5.235987755982989" effort="200"/>
  </joint>
  <link name="link_2"/>
  <joint name="joint_a3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0.365 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.6477381366681487" upper="1.3089969389957472" velocity="6.544984694978735" effort="100"/>
  </joint>
  <link name="link_3"/>
  <joint name="joint_a4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0.09 0 0" rpy="1.57 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.3161255787892263" upper="3.3161255787892263" velocity="7.155849933176751" effort="30"/>
  </joint>
  <link name="link_4"/>
  <joint name="joint_a5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0 0 -0.405" rpy="-1.57 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" velocity="7.155849933176751" effort="30"/>
  </joint>
  <link name="link_5"/>
  <joint name="joint_a6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0 0 0" rpy="-1.57 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2482787221397" upper="6.2482787221397" velocity="11.519173063162574" effort="20"/>
  </joint>
  <link name="link_6"/>
  <joint name="tool0_joint" type="fixed">
    <parent link="link_6"/>
    <child link="tool0"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
  </joint>
  <link name="tool0"/>
</robot>
