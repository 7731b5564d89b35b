<?xml version="1.0"?>
<!-- Robotiq 2F-85, authored for r2s2r from Robotiq's published figures: 85 mm stroke, drive 0-0.8 rad, parallel four-bar fingers (outer knuckle 57 mm), grip force 20-235 N (modelled at 60 N: 60 N x 57 mm = 3.4 N m at the knuckles). Meshes use package:// URIs. -->
<robot name="robotiq_2f85">
  <link name="base_link">
    <inertial><origin xyz="0 0 0.0305"/><mass value="0.6"/><inertia ixx="0.0008" ixy="0" ixz="0" iyy="0.0008" iyz="0" izz="0.0005"/></inertial>
    <collision><origin xyz="0 0 0.0305"/><geometry><box size="0.075 0.05 0.061"/></geometry></collision>
  </link>
  <link name="left_outer_knuckle">
    <collision><geometry><mesh filename="package://robotiq_2f85_description/meshes/outer_knuckle.stl"/></geometry></collision>
  </link>
  <link name="left_finger">
    <inertial><origin xyz="-0.011 0 0.022"/><mass value="0.02"/><inertia ixx="4e-6" ixy="0" ixz="0" iyy="4e-6" iyz="0" izz="1e-6"/></inertial>
    <collision><geometry><mesh filename="package://robotiq_2f85_description/meshes/inner_finger.stl"/></geometry></collision>
  </link>
  <joint name="drive_joint" type="revolute">
    <parent link="base_link"/>
    <child link="left_outer_knuckle"/>
    <origin xyz="0.0306 0 0.0613" rpy="0 0.55 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.8" effort="3.4" velocity="2.0"/>
  </joint>
  <!-- Turns back by the knuckle's angle, so the pad stays parallel (the URDF tree cannot
       close the four-bar loop; the mimic coupling does). -->
  <joint name="left_finger_joint" type="revolute">
    <parent link="left_outer_knuckle"/>
    <child link="left_finger"/>
    <origin xyz="0 0 0.057" rpy="0 -0.55 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.8" effort="8.0" velocity="2.0"/>
    <mimic joint="drive_joint" multiplier="1" offset="0"/>
  </joint>
  <link name="left_inner_knuckle">
    <inertial><origin xyz="0 0 0.0285"/><mass value="0.01"/><inertia ixx="3e-6" ixy="0" ixz="0" iyy="3e-6" iyz="0" izz="1e-7"/></inertial>
  </link>
  <joint name="left_inner_knuckle_joint" type="revolute">
    <parent link="base_link"/>
    <child link="left_inner_knuckle"/>
    <origin xyz="0.017599999999999998 0 0.0673" rpy="0 0.55 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.8" effort="3.4" velocity="2.0"/>
    <mimic joint="drive_joint" multiplier="1" offset="0"/>
  </joint>
  <link name="right_outer_knuckle">
    <collision><geometry><mesh filename="package://robotiq_2f85_description/meshes/outer_knuckle.stl"/></geometry></collision>
  </link>
  <link name="right_finger">
    <inertial><origin xyz="0.011 0 0.022"/><mass value="0.02"/><inertia ixx="4e-6" ixy="0" ixz="0" iyy="4e-6" iyz="0" izz="1e-6"/></inertial>
    <collision><origin rpy="0 0 3.141592653589793"/><geometry><mesh filename="package://robotiq_2f85_description/meshes/inner_finger.stl"/></geometry></collision>
  </link>
  <joint name="right_outer_knuckle_joint" type="revolute">
    <parent link="base_link"/>
    <child link="right_outer_knuckle"/>
    <origin xyz="-0.0306 0 0.0613" rpy="0 -0.55 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.8" effort="3.4" velocity="2.0"/>
    <mimic joint="drive_joint" multiplier="1" offset="0"/>
  </joint>
  <!-- Turns back by the knuckle's angle, so the pad stays parallel (the URDF tree cannot
       close the four-bar loop; the mimic coupling does). -->
  <joint name="right_finger_joint" type="revolute">
    <parent link="right_outer_knuckle"/>
    <child link="right_finger"/>
    <origin xyz="0 0 0.057" rpy="0 0.55 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.8" effort="8.0" velocity="2.0"/>
    <mimic joint="drive_joint" multiplier="1" offset="0"/>
  </joint>
  <link name="right_inner_knuckle">
    <inertial><origin xyz="0 0 0.0285"/><mass value="0.01"/><inertia ixx="3e-6" ixy="0" ixz="0" iyy="3e-6" iyz="0" izz="1e-7"/></inertial>
  </link>
  <joint name="right_inner_knuckle_joint" type="revolute">
    <parent link="base_link"/>
    <child link="right_inner_knuckle"/>
    <origin xyz="-0.017599999999999998 0 0.0673" rpy="0 -0.55 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.8" effort="3.4" velocity="2.0"/>
    <mimic joint="drive_joint" multiplier="1" offset="0"/>
  </joint>
</robot>
