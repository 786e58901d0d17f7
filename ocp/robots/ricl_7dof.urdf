<?xml version="1.0"?>
<!-- ricl-7dof: a 7-joint serial arm of the proportions of a collaborative arm (joint axes z, y, z, -y, z, y, z;
     about 1.3 m tall), written for ricl's tests: inertial data only, no meshes, made-up but physical numbers
     (positive masses, inertia tensors that satisfy the triangle inequalities, some rotated inertial frames and
     off-diagonal terms so that every part of the URDF convention is exercised).  Licence: the ricl
     project's (MIT, see pyproject.toml). -->
<robot name="ricl_7dof">
  <link name="base"/>
  <link name="link1">
    <inertial>
      <origin xyz="0.0075 0.0238 0.0965" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.0116" ixy="-0.001148" ixz="0.000745" iyy="0.0128" iyz="0.000689" izz="0.02198"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="-0.0019 -0.0118 0.0667" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.01208" ixy="0.000129" ixz="0.001197" iyy="0.01512" iyz="0.000707" izz="0.01607"/>
    </inertial>
  </link>
  <link name="link3">
    <inertial>
      <origin xyz="0.0073 0.0293 0.0629" rpy="0.3 -0.2 0.1"/>
      <mass value="3.0"/>
      <inertia ixx="0.00792" ixy="-0.000606" ixz="1.9e-05" iyy="0.01335" iyz="-4.4e-05" izz="0.00653"/>
    </inertial>
  </link>
  <link name="link4">
    <inertial>
      <origin xyz="0.025 0.0078 0.0808" rpy="0 0 0"/>
      <mass value="2.7"/>
      <inertia ixx="0.01077" ixy="-0.00034" ixz="0.000212" iyy="0.00807" iyz="-0.000331" izz="0.00553"/>
    </inertial>
  </link>
  <link name="link5">
    <inertial>
      <origin xyz="-0.0078 -0.0298 0.0998" rpy="0 0 0"/>
      <mass value="1.7"/>
      <inertia ixx="0.00445" ixy="9e-06" ixz="0.000309" iyy="0.00522" iyz="0.000124" izz="0.00939"/>
    </inertial>
  </link>
  <link name="link6">
    <inertial>
      <origin xyz="0.0145 -0.0245 0.0825" rpy="0.3 -0.2 0.1"/>
      <mass value="1.8"/>
      <inertia ixx="0.00726" ixy="0.000122" ixz="-0.000547" iyy="0.00987" iyz="-0.000139" izz="0.0062"/>
    </inertial>
  </link>
  <link name="link7">
    <inertial>
      <origin xyz="-0.0106 -0.021 0.099" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.00106" ixy="2.2e-05" ixz="2.9e-05" iyy="0.00177" iyz="3.7e-05" izz="0.00131"/>
    </inertial>
  </link>
  <link name="tool">
    <inertial>
      <origin xyz="0 0 0.05"/>
      <mass value="0.5"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0003"/>
    </inertial>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="100" velocity="2"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.19" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.9" upper="2.9" effort="100" velocity="2"/>
  </joint>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 0.21" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="100" velocity="2"/>
  </joint>
  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0 0.19" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.9" upper="2.9" effort="100" velocity="2"/>
  </joint>
  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0.21" rpy="0.1 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="100" velocity="2"/>
  </joint>
  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0.0607 0.19" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.9" upper="2.9" effort="100" velocity="2"/>
  </joint>
  <joint name="joint7" type="revolute">
    <parent link="link6"/>
    <child link="link7"/>
    <origin xyz="0 -0.0607 0.081" rpy="0 0.2 -0.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="100" velocity="2"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="link7"/>
    <child link="tool"/>
    <origin xyz="0 0 0.045" rpy="0 0 0.7"/>
  </joint>
</robot>
