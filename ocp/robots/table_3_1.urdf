<?xml version="1.0"?>
<!-- The planar 2-link arm of the thesis's Table 3.1 (m1 = 2 kg, m2 = 0.85 kg, l1 = l2 = 0.4 m,
     I1 = I2 = 0.02 kg m^2 about each centre of mass, which lies mid-link), moving in the x-y plane
     (joint axes along z).  Inertial data only, no meshes.  Written for ricl from the thesis's
     printed numbers; licence: the ricl project's (MIT, see pyproject.toml).  The inertias about the
     links' own x and y axes do not enter the planar motion; they are set to the same values so that
     the inertia tensors are physical. -->
<robot name="table_3_1">
  <link name="base"/>
  <link name="link1">
    <inertial>
      <origin xyz="0.2 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.2 0 0"/>
      <mass value="0.85"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>
    </inertial>
  </link>
  <link name="tip"/>
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="50" velocity="10"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.4 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="50" velocity="10"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="link2"/>
    <child link="tip"/>
    <origin xyz="0.4 0 0"/>
  </joint>
</robot>
