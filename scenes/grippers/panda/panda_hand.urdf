<?xml version="1.0"?>
<!-- Franka Emika Panda hand, authored for r2s2r from Franka's published dimensions:
     80 mm stroke (two prismatic fingers, 0-40 mm each), 70 N continuous grip force,
     finger joints 58.4 mm below the flange, TCP 103.4 mm below it. The fingers have no
     <inertial>: their mass comes from the mesh hull (density 1000 kg/m3). -->
<robot name="panda_hand">
  <link name="panda_hand">
    <inertial>
      <origin xyz="0 0 0.03"/>
      <mass value="0.73"/>
      <inertia ixx="0.0025" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0024"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.029"/>
      <geometry><box size="0.04 0.2 0.05"/></geometry>
    </collision>
  </link>
  <link name="panda_hand_tcp"/>
  <joint name="panda_hand_tcp_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_hand_tcp"/>
    <origin xyz="0 0 0.1034"/>
  </joint>
  <link name="panda_leftfinger">
    <collision>
      <geometry><mesh filename="meshes/finger.obj" scale="0.001 0.001 0.001"/></geometry>
    </collision>
  </link>
  <link name="panda_rightfinger">
    <collision>
      <geometry><mesh filename="meshes/finger.obj" scale="0.001 0.001 0.001"/></geometry>
    </collision>
  </link>
  <joint name="panda_finger_joint1" type="prismatic">
    <parent link="panda_hand"/>
    <child link="panda_leftfinger"/>
    <origin xyz="0 0 0.0584"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.04" effort="70" velocity="0.2"/>
  </joint>
  <!-- The right finger is the left one turned half a turn about z. -->
  <joint name="panda_finger_joint2" type="prismatic">
    <parent link="panda_hand"/>
    <child link="panda_rightfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 3.141592653589793"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.04" effort="70" velocity="0.2"/>
    <mimic joint="panda_finger_joint1"/>
  </joint>
</robot>
