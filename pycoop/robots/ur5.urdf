<?xml version="1.0" encoding="utf-8"?>
<!--
  UR5 (CB3), mesh-free, for pycoop.

  Sources
  * Kinematics: Universal Robots' published DH table for the UR5 ("Parameters for calculations of
    kinematics and dynamics", universal-robots.com), in metres and radians:
        d1 = 0.089159, a2 = -0.425, a3 = -0.39225, d4 = 0.10915, d5 = 0.09465, d6 = 0.0823,
        alpha = (pi/2, 0, 0, pi/2, -pi/2, 0), theta_i = q_i (zero offsets).
    written in the link-frame layout of ROS-Industrial's ur_description (ur5.urdf.xacro), so that link
    names, frames and joint zeros are those of every UR5 URDF in use:
        shoulder_height  = d1      = 0.089159   (base_link -> shoulder_pan_joint, along z)
        shoulder_offset            = 0.13585    (shoulder -> upper arm, along y)
        upper_arm_length = -a2     = 0.425
        elbow_offset               = 0.1197     (upper arm -> forearm, along -y)
        forearm_length   = -a3     = 0.39225
        wrist_1_length   = d4 - shoulder_offset + elbow_offset = 0.093
        wrist_2_length   = d5      = 0.09465
        wrist_3_length   = d6      = 0.0823     (wrist_3_link -> tool0)
    tool0 in the frame `base` (base_link turned by pi about z, the UR controller's base frame) is
    exactly the DH forward kinematics of the table above.
  * Inertial values: ur_description's ur5.urdf.xacro (the version shipped by example-robot-data 6.0.0
    as robots/ur_description/urdf/ur5_robot.urdf): masses 4.0 (base), 3.7, 8.393, 2.275, 1.219,
    1.219, 0.1879 kg; each link a solid cylinder about its own z-axis (xacro macro
    cylinder_inertial: ixx = iyy = 0.0833333 m (3 r^2 + h^2), izz = m r^2 / 2), centred on the link
    frame except the upper arm (z = 0.28) and forearm (z = 0.25):
        base r 0.06 h 0.05; shoulder r 0.06 h 0.15; upper arm r 0.06 h 0.56; forearm r 0.06 h 0.5;
        wrist 1, 2 and 3 r 0.6 h 0.12.
    Differences from Universal Robots' own published dynamics (kept here on purpose, so this file
    equals example-robot-data's UR5; tests/test_robot_files.py checks both statements):
      - the wrist radius 0.6 m is a tenfold typo for 0.06 m: the wrist inertias are 100x (izz) and
        about 40x (ixx, iyy) too large (izz = 0.219 kg m^2 for a 1.2 kg wrist);
        ros-industrial/universal_robot PR #426 (2019, "Wrist dimensions of ur5 were completely
        off") corrected the wrist cylinders upstream later;
      - UR publishes a forearm mass of 2.33 kg (2.275 here) and centres of mass off the link axes
        (e.g. upper arm at 0.2125 m along the link, forearm at 0.15 m, in DH frames); ur_description
        centred each cylinder instead.
  No <visual> or <collision> geometry: the file needs no meshes. The fixed link `base` (the UR
  controller's base frame) and `tool0` (the flange, the all-zeros TCP) carry no mass.
-->
<robot name="ur5">
  <link name="base_link">
    <inertial>
      <mass value="4.0"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <inertia ixx="0.00443333156" ixy="0.0" ixz="0.0" iyy="0.00443333156" iyz="0.0" izz="0.0072"/>
    </inertial>
  </link>

  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0.0 0.0 0.089159" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150.0" velocity="3.15"/>
  </joint>
  <link name="shoulder_link">
    <inertial>
      <mass value="3.7"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <inertia ixx="0.010267495893" ixy="0.0" ixz="0.0" iyy="0.010267495893" iyz="0.0" izz="0.00666"/>
    </inertial>
  </link>

  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0.0 0.13585 0.0" rpy="0.0 1.5707963267948966 0.0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150.0" velocity="3.15"/>
  </joint>
  <link name="upper_arm_link">
    <inertial>
      <mass value="8.393"/>
      <origin xyz="0.0 0.0 0.28" rpy="0 0 0"/>
      <inertia ixx="0.22689067591" ixy="0.0" ixz="0.0" iyy="0.22689067591" iyz="0.0" izz="0.0151074"/>
    </inertial>
  </link>

  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="0.0 -0.1197 0.425" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150.0" velocity="3.15"/>
  </joint>
  <link name="forearm_link">
    <inertial>
      <mass value="2.275"/>
      <origin xyz="0.0 0.0 0.25" rpy="0 0 0"/>
      <inertia ixx="0.049443313556" ixy="0.0" ixz="0.0" iyy="0.049443313556" iyz="0.0" izz="0.004095"/>
    </inertial>
  </link>

  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="0.0 0.0 0.39225" rpy="0.0 1.5707963267948966 0.0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28.0" velocity="3.2"/>
  </joint>
  <link name="wrist_1_link">
    <inertial>
      <mass value="1.219"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <inertia ixx="0.111172755531" ixy="0.0" ixz="0.0" iyy="0.111172755531" iyz="0.0" izz="0.21942"/>
    </inertial>
  </link>

  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0.0 0.093 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28.0" velocity="3.2"/>
  </joint>
  <link name="wrist_2_link">
    <inertial>
      <mass value="1.219"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <inertia ixx="0.111172755531" ixy="0.0" ixz="0.0" iyy="0.111172755531" iyz="0.0" izz="0.21942"/>
    </inertial>
  </link>

  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0.0 0.0 0.09465" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28.0" velocity="3.2"/>
  </joint>
  <link name="wrist_3_link">
    <inertial>
      <mass value="0.1879"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <inertia ixx="0.0171364731454" ixy="0.0" ixz="0.0" iyy="0.0171364731454" iyz="0.0" izz="0.033822"/>
    </inertial>
  </link>

  <joint name="wrist_3_link-tool0_fixed_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="tool0"/>
    <origin xyz="0.0 0.0823 0.0" rpy="-1.5707963267948966 0.0 0.0"/>
  </joint>
  <link name="tool0">
    <inertial>
      <mass value="0.0"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0"/>
    </inertial>
  </link>

  <joint name="base_link-base_fixed_joint" type="fixed">
    <parent link="base_link"/>
    <child link="base"/>
    <origin xyz="0 0 0" rpy="0 0 -3.141592653589793"/>
  </joint>
  <link name="base">
    <inertial>
      <mass value="0.0"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0"/>
    </inertial>
  </link>
</robot>
