<?xml version="1.0"?>
<!--
  Samsung FARA-AT2, first three joints, from Table 1 of Nguyen et al., "Fixed-Time Sliding
  Mode-Based Active Disturbance Rejection Tracking Control Method for Robot Manipulators",
  Machines 2023, 11(2), 140.

  Geometric reading (the paper gives lengths, masses, centres of mass and inertias, but no
  frames). Every value of Table 1 is used exactly as printed, with these conventions:
  * Units: lengths in m, masses in kg, inertias in kg m^2. The centres of mass are printed
    "x 10^-3" under a "(mm)" heading; the numbers are metres (e.g. -98.3e-3 m), which is the
    only reading that fits links of 0.15-0.41 m.
  * Each link's frame sits on the axis of the joint that carries it (URDF convention); its
    centre of mass and its diagonal inertia tensor (principal axes along the link frame) are
    expressed in that frame.
  * The links are laid out so that every printed centre of mass falls inside its link:
    - joint1 turns about the vertical z axis at the top of the base column, l1 = 0.15 m above
      the base; the column hangs below link1's frame (c1z = -85.4 mm);
    - joint2 (shoulder) turns about the horizontal y axis, on joint1's axis; at q = 0 the upper
      arm (l2 = 0.255 m) hangs straight down (-z), its centre of mass 156.9 mm below the
      shoulder;
    - joint3 (elbow) turns about y, parallel to joint2, at the lower end of the upper arm; at
      q = 0 the forearm (l3 = 0.41 m) points horizontally forward (+x), its centre of mass
      54.6 mm along it and 80.5 mm above its axis;
    - the tool point (frame "tool") is at the forearm's end, l3 along +x.
  * Visuals (for viewers only; Pinocchio ignores them, the dynamics come from <inertial>):
    simple shapes from Table 1's lengths: a 0.02 m base plate and link1's column up to its
    frame (together l1 = 0.15 m); link2 a cylinder of l2 = 0.255 m along -z; link3 a cylinder
    of l3 = 0.41 m along +x; the tool a small sphere.
  * Gravity is -9.81 m/s^2 along the base z axis. Joint limits are not modelled (the reference
    of eq 28 stays within +-1 rad); effort limits are the actuator limits used for saturation.
-->
<robot name="fara_at2">
  <material name="base_grey"><color rgba="0.35 0.35 0.38 1"/></material>
  <material name="arm_blue"><color rgba="0.12 0.36 0.70 1"/></material>
  <material name="arm_orange"><color rgba="0.93 0.55 0.14 1"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><box size="0.30 0.30 0.02"/></geometry>
      <material name="base_grey"/>
    </visual>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="300.0" velocity="3.0"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="-0.0983 -0.0029 -0.0854" rpy="0 0 0"/>
      <mass value="56.5"/>
      <inertia ixx="0.39" ixy="0" ixz="0" iyy="0.59" iyz="0" izz="0.56"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.065" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.13"/></geometry>
      <material name="base_grey"/>
    </visual>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="300.0" velocity="3.0"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="-0.0055 0.000001 -0.1569" rpy="0 0 0"/>
      <mass value="35.6"/>
      <inertia ixx="0.76" ixy="0" ixz="0" iyy="0.44" iyz="0" izz="0.39"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1275" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.255"/></geometry>
      <material name="arm_blue"/>
    </visual>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 -0.255" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="150.0" velocity="3.0"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.0546 -0.00001 0.0805" rpy="0 0 0"/>
      <mass value="58.9"/>
      <inertia ixx="0.22" ixy="0" ixz="0" iyy="1.2" iyz="0" izz="1.2"/>
    </inertial>
    <visual>
      <origin xyz="0.205 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.035" length="0.41"/></geometry>
      <material name="arm_orange"/>
    </visual>
  </link>

  <joint name="tool_joint" type="fixed">
    <parent link="link3"/>
    <child link="tool"/>
    <origin xyz="0.41 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tool">
    <visual>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="base_grey"/>
    </visual>
  </link>
</robot>
