<?xml version="1.0"?>
<!-- pycoop test fixture: a 6-DOF chain base_link -> tool0 with every feature read_chain handles.
     Revolute, continuous and prismatic joints; a non-unit, unaligned axis and a negative one;
     fixed joints before joint 1, between joints 3 and 4 (a link with mass and a mesh-only frame),
     and after joint 6 (flange with mass, massless tool0); a fixed link with mass hanging off
     link2 (merged into it); a moving finger off link6 (not part of the chain); a root link
     "world" above base_link. The meshes do not exist: they must never be opened. -->
<robot name="six_dof">
  <link name="world"/>
  <joint name="world_joint" type="fixed">
    <parent link="world"/><child link="base_link"/>
    <origin xyz="0.1 0.2 0.3" rpy="0.1 0.2 0.3"/>
  </joint>
  <link name="base_link">
    <visual><geometry><mesh filename="package://no_such_package/meshes/base.dae"/></geometry></visual>
    <collision><geometry><mesh filename="meshes/no_such_base.stl"/></geometry></collision>
    <inertial><mass value="4.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="base_mount_joint" type="fixed">
    <parent link="base_link"/><child link="base_mount"/>
    <origin xyz="0 0 0.05" rpy="0 0 0.5"/>
  </joint>
  <link name="base_mount">
    <inertial><mass value="1.0"/><inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.003"/></inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base_mount"/><child link="link1"/>
    <origin xyz="0 0 0.1" rpy="0.1 -0.2 0.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="3"/>
  </joint>
  <link name="link1">
    <visual><geometry><mesh filename="package://no_such_package/meshes/link1.dae"/></geometry></visual>
    <inertial>
      <origin xyz="0.01 -0.02 0.05" rpy="0.2 0.1 -0.3"/>
      <mass value="3.0"/>
      <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.0015" izz="0.04"/>
    </inertial>
  </link>
  <joint name="j2" type="continuous">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0.05 0.1 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.15 0 0.01" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.005" ixy="0" ixz="0.0005" iyy="0.05" iyz="0" izz="0.05"/>
    </inertial>
  </link>
  <joint name="sensor_joint" type="fixed">
    <parent link="link2"/><child link="sensor"/>
    <origin xyz="0.1 0.05 -0.03" rpy="0.4 -0.5 0.6"/>
  </joint>
  <link name="sensor">
    <inertial>
      <origin xyz="0.01 0.02 0.03" rpy="-0.3 0.2 0.1"/>
      <mass value="0.3"/>
      <inertia ixx="0.0004" ixy="0.00005" ixz="0.00002" iyy="0.0005" iyz="-0.00003" izz="0.0006"/>
    </inertial>
  </link>
  <joint name="j3" type="prismatic">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0.3 0 0" rpy="0 0.4 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.1" upper="0.1" effort="100" velocity="1"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 0 0.1"/>
      <mass value="1.5"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.002"/>
    </inertial>
  </link>
  <joint name="spacer_joint" type="fixed">
    <parent link="link3"/><child link="spacer"/>
    <origin xyz="0 0 0.2" rpy="0.3 0 0"/>
  </joint>
  <link name="spacer">
    <inertial>
      <origin xyz="0.02 0 0.04" rpy="0 0.3 0.2"/>
      <mass value="0.8"/>
      <inertia ixx="0.001" ixy="0.0001" ixz="0" iyy="0.0012" iyz="0.0002" izz="0.0015"/>
    </inertial>
  </link>
  <joint name="spacer_frame_joint" type="fixed">
    <parent link="spacer"/><child link="spacer_frame"/>
    <origin xyz="0 0.01 0.02" rpy="0 0 0.25"/>
  </joint>
  <link name="spacer_frame">
    <visual><geometry><mesh filename="file:///no/such/dir/spacer.stl"/></geometry></visual>
  </link>
  <joint name="j4" type="revolute">
    <parent link="spacer_frame"/><child link="link4"/>
    <origin xyz="0 0.1 0.25" rpy="0 0 -0.7"/>
    <axis xyz="0 1 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0 0.03 0.02" rpy="0.1 0.2 0.3"/>
      <mass value="1.2"/>
      <inertia ixx="0.003" ixy="-0.0002" ixz="0.0001" iyy="0.004" iyz="0" izz="0.0035"/>
    </inertial>
  </link>
  <joint name="j5" type="revolute">
    <parent link="link4"/><child link="link5"/>
    <origin xyz="0.02 0 0.09" rpy="-0.2 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-3" upper="3" effort="20" velocity="3"/>
  </joint>
  <link name="link5">
    <inertial>
      <mass value="0.9"/>
      <inertia ixx="0.0011" ixy="0" ixz="0" iyy="0.0012" iyz="0" izz="0.0013"/>
    </inertial>
  </link>
  <joint name="j6" type="revolute">
    <parent link="link5"/><child link="link6"/>
    <origin xyz="0 0.08 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="20" velocity="3"/>
  </joint>
  <link name="link6">
    <inertial>
      <origin xyz="0.01 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/>
    </inertial>
  </link>
  <joint name="flange_joint" type="fixed">
    <parent link="link6"/><child link="flange"/>
    <origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>
  <link name="flange">
    <inertial>
      <origin xyz="0 0 0.01"/>
      <mass value="0.2"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.00015"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="flange"/><child link="tool0"/>
    <origin xyz="0 0 0.03" rpy="0 0 3.141592653589793"/>
  </joint>
  <link name="tool0"/>
  <joint name="finger_joint" type="prismatic">
    <parent link="link6"/><child link="finger"/>
    <origin xyz="0.06 0.02 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="10" velocity="0.1"/>
  </joint>
  <link name="finger">
    <inertial>
      <mass value="0.05"/>
      <inertia ixx="0.00001" ixy="0" ixz="0" iyy="0.00001" iyz="0" izz="0.00001"/>
    </inertial>
  </link>
</robot>
