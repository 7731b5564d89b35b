<?xml version="1.0"?>
<!-- UFactory xArm gripper, authored for r2s2r from UFactory's published figures: 0-86 mm stroke, drive joint 0-0.85 rad, parallel four-bar linkage fingers (knuckle 53 mm), about 30 N at the pads (30 N x 53 mm = 1.6 N m at the knuckles). The finger pads are a COLLADA mesh; the inner knuckles have no collision (they only close the four-bar visually). -->
<robot name="xarm_gripper">
  <link name="base_link">
    <inertial><origin xyz="0 0 0.035"/><mass value="0.6"/><inertia ixx="0.0008" ixy="0" ixz="0" iyy="0.0008" iyz="0" izz="0.0005"/></inertial>
    <collision><origin xyz="0 0 0.035"/><geometry><box size="0.06 0.04 0.07"/></geometry></collision>
  </link>
  <link name="left_outer_knuckle">
    <collision><origin xyz="0 0 0.0265"/><geometry><box size="0.008 0.02 0.053"/></geometry></collision>
  </link>
  <link name="left_finger">
    
    <collision><geometry><mesh filename="meshes/finger_pad.dae" scale="1 1 1"/></geometry></collision>
  </link>
  <joint name="drive_joint" type="revolute">
    <parent link="base_link"/>
    <child link="left_outer_knuckle"/>
    <origin xyz="0.02 0 0.07" rpy="0 0.6 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.85" effort="1.6" velocity="2.0"/>
  </joint>
  <!-- Turns back by the knuckle's angle, so the pad stays parallel (the URDF tree cannot
       close the four-bar loop; the mimic coupling does). -->
  <joint name="left_finger_joint" type="revolute">
    <parent link="left_outer_knuckle"/>
    <child link="left_finger"/>
    <origin xyz="0 0 0.053" rpy="0 -0.6 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.85" effort="4.0" velocity="2.0"/>
    <mimic joint="drive_joint" multiplier="1" offset="0"/>
  </joint>
  <link name="left_inner_knuckle">
    <inertial><origin xyz="0 0 0.0265"/><mass value="0.01"/><inertia ixx="3e-6" ixy="0" ixz="0" iyy="3e-6" iyz="0" izz="1e-7"/></inertial>
  </link>
  <joint name="left_inner_knuckle_joint" type="revolute">
    <parent link="base_link"/>
    <child link="left_inner_knuckle"/>
    <origin xyz="0.007000000000000001 0 0.07600000000000001" rpy="0 0.6 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.85" effort="1.6" velocity="2.0"/>
    <mimic joint="drive_joint" multiplier="1" offset="0"/>
  </joint>
  <link name="right_outer_knuckle">
    <collision><origin xyz="0 0 0.0265"/><geometry><box size="0.008 0.02 0.053"/></geometry></collision>
  </link>
  <link name="right_finger">
    
    <collision><origin rpy="0 0 3.141592653589793"/><geometry><mesh filename="meshes/finger_pad.dae" scale="1 1 1"/></geometry></collision>
  </link>
  <joint name="right_outer_knuckle_joint" type="revolute">
    <parent link="base_link"/>
    <child link="right_outer_knuckle"/>
    <origin xyz="-0.02 0 0.07" rpy="0 -0.6 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.85" effort="1.6" velocity="2.0"/>
    <mimic joint="drive_joint" multiplier="1" offset="0"/>
  </joint>
  <!-- Turns back by the knuckle's angle, so the pad stays parallel (the URDF tree cannot
       close the four-bar loop; the mimic coupling does). -->
  <joint name="right_finger_joint" type="revolute">
    <parent link="right_outer_knuckle"/>
    <child link="right_finger"/>
    <origin xyz="0 0 0.053" rpy="0 0.6 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.85" effort="4.0" velocity="2.0"/>
    <mimic joint="drive_joint" multiplier="1" offset="0"/>
  </joint>
  <link name="right_inner_knuckle">
    <inertial><origin xyz="0 0 0.0265"/><mass value="0.01"/><inertia ixx="3e-6" ixy="0" ixz="0" iyy="3e-6" iyz="0" izz="1e-7"/></inertial>
  </link>
  <joint name="right_inner_knuckle_joint" type="revolute">
    <parent link="base_link"/>
    <child link="right_inner_knuckle"/>
    <origin xyz="-0.007000000000000001 0 0.07600000000000001" rpy="0 -0.6 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.85" effort="1.6" velocity="2.0"/>
    <mimic joint="drive_joint" multiplier="1" offset="0"/>
  </joint>
</robot>
