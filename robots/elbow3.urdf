<?xml version="1.0"?>
<!-- The robot of robots/elbow3.yaml as a URDF (docs/spatial.md): link frames at the joints (the URDF
     way), each link's inertial origin placed at the DH frame's rotation so that the centres of mass
     and inertia tensors are the DH file's numbers; the tip tool0 behind a fixed joint is DH frame 3.
     rrarm-derive with the tip tool0 gives the same dynamics as robots/elbow3.yaml. -->
<robot name="elbow3">
  <link name="base_link"/>
  <joint name="waist" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="3"/>
    <dynamics damping="0.2"/>
  </joint>
  <link name="link1">
    <inertial>
      <!-- DH frame 1 = Tz(0.4) Rx(pi/2) of this frame; com (0, -0.2, 0) there -->
      <origin xyz="0 0 0.2" rpy="1.5707963267948966 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.06" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.06"/>
    </inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.4" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="3"/>
    <dynamics damping="0.15"/>
  </joint>
  <link name="link2">
    <inertial>
      <!-- DH frame 2 = Tx(0.5) of this frame; com (-0.25, 0, 0.02) there -->
      <origin xyz="0.25 0 0.02" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.004" ixy="0.001" ixz="0" iyy="0.065" iyz="0.0005" izz="0.065"/>
    </inertial>
  </link>
  <joint name="elbow" type="continuous">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.1"/>
  </joint>
  <link name="link3">
    <inertial>
      <!-- DH frame 3 = Tx(0.4) of this frame; com (-0.2, 0, 0) there -->
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.002" ixy="0" ixz="0.0003" iyy="0.028" iyz="0" izz="0.028"/>
    </inertial>
  </link>
  <joint name="tool" type="fixed">
    <parent link="link3"/>
    <child link="tool0"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tool0"/>
</robot>
