<?xml version="1.0"?>
<!--
  widow_go1: Unitree Go1 quadruped with an Interbotix WidowX 250s arm on its back.
  Primitive-only model (no mesh files). Provenance and changes: see README.md next to this file.
  Go1 masses, inertias and joint limits: the older unitree_ros Go1 used in the DWBC widowGo1.urdf (no rotor links).
  Floating base: trunk. Joint order in this file: FR, FL, RR, RL legs (hip, thigh, calf),
  then the 6 arm joints, then the 2 finger slides. No damping/friction tags: the controller models them.
-->
<robot name="widow_go1">
  <material name="grey"><color rgba="0.35 0.35 0.38 1"/></material>
  <material name="dark"><color rgba="0.12 0.12 0.12 1"/></material>
  <material name="orange"><color rgba="0.95 0.45 0.1 1"/></material>

  <!-- ======================= Unitree Go1 ======================= -->
  <!-- floating base; box top face at z = +0.057 carries the arm -->
  <link name="trunk">
    <inertial>
      <origin xyz="0.0223 0.002 -0.0005" rpy="0 0 0"/>
      <mass value="5.204"/>
      <inertia ixx="0.0168352" ixy="0.0004636" ixz="0.0002368" iyy="0.0656071" iyz="3.667e-05" izz="0.0742721"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.3762 0.0935 0.114"/>
      </geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.3762 0.0935 0.114"/>
      </geometry>
    </collision>
  </link>
  <link name="imu_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/>
    </inertial>
  </link>
  <joint name="imu_joint" type="fixed">
    <origin xyz="-0.01592 -0.06659 -0.00617" rpy="0 0 0"/>
    <parent link="trunk"/>
    <child link="imu_link"/>
  </joint>

  <!-- FR leg -->
  <link name="FR_hip">
    <inertial>
      <origin xyz="-0.00541 0.00074 6e-06" rpy="0 0 0"/>
      <mass value="0.591"/>
      <inertia ixx="0.00037427" ixy="0" ixz="0" iyy="0.00063592" iyz="0" izz="0.00045765"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.08 0" rpy="1.5707963267948966 0 0"/>
      <geometry>
        <cylinder radius="0.046" length="0.04"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 -0.08 0" rpy="1.5707963267948966 0 0"/>
      <geometry>
        <cylinder radius="0.046" length="0.04"/>
      </geometry>
    </collision>
  </link>
  <joint name="FR_hip_joint" type="revolute">
    <origin xyz="0.1881 -0.04675 0" rpy="0 0 0"/>
    <parent link="trunk"/>
    <child link="FR_hip"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.0471976" upper="1.0471976" effort="23.7" velocity="30.1"/>
  </joint>
  <link name="FR_thigh">
    <inertial>
      <origin xyz="-0.003468 0.018947 -0.032736" rpy="0 0 0"/>
      <mass value="0.92"/>
      <inertia ixx="0.0058516" ixy="0" ixz="0" iyy="0.0055962" iyz="0" izz="0.0010716"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <box size="0.034 0.0245 0.213"/>
      </geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <box size="0.034 0.0245 0.213"/>
      </geometry>
    </collision>
  </link>
  <joint name="FR_thigh_joint" type="revolute">
    <origin xyz="0 -0.08 0" rpy="0 0 0"/>
    <parent link="FR_hip"/>
    <child link="FR_thigh"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.6632251" upper="2.9670597" effort="23.7" velocity="30.1"/>
  </joint>
  <link name="FR_calf">
    <inertial>
      <origin xyz="0.006286 0.001307 -0.122269" rpy="0 0 0"/>
      <mass value="0.131"/>
      <inertia ixx="0.0029392" ixy="0" ixz="0" iyy="0.0029558" iyz="0" izz="3.0273e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <box size="0.016 0.016 0.213"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <box size="0.016 0.016 0.213"/>
      </geometry>
    </collision>
  </link>
  <joint name="FR_calf_joint" type="revolute">
    <origin xyz="0 0 -0.213" rpy="0 0 0"/>
    <parent link="FR_thigh"/>
    <child link="FR_calf"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.7227136" upper="-0.837758" effort="23.7" velocity="30.1"/>
  </joint>
  <link name="FR_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="9.6e-06" ixy="0" ixz="0" iyy="9.6e-06" iyz="0" izz="9.6e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
    </collision>
  </link>
  <joint name="FR_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.213" rpy="0 0 0"/>
    <parent link="FR_calf"/>
    <child link="FR_foot"/>
  </joint>

  <!-- FL leg -->
  <link name="FL_hip">
    <inertial>
      <origin xyz="-0.00541 -0.00074 6e-06" rpy="0 0 0"/>
      <mass value="0.591"/>
      <inertia ixx="0.00037427" ixy="0" ixz="0" iyy="0.00063592" iyz="0" izz="0.00045765"/>
    </inertial>
    <visual>
      <origin xyz="0 0.08 0" rpy="1.5707963267948966 0 0"/>
      <geometry>
        <cylinder radius="0.046" length="0.04"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0.08 0" rpy="1.5707963267948966 0 0"/>
      <geometry>
        <cylinder radius="0.046" length="0.04"/>
      </geometry>
    </collision>
  </link>
  <joint name="FL_hip_joint" type="revolute">
    <origin xyz="0.1881 0.04675 0" rpy="0 0 0"/>
    <parent link="trunk"/>
    <child link="FL_hip"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.0471976" upper="1.0471976" effort="23.7" velocity="30.1"/>
  </joint>
  <link name="FL_thigh">
    <inertial>
      <origin xyz="-0.003468 -0.018947 -0.032736" rpy="0 0 0"/>
      <mass value="0.92"/>
      <inertia ixx="0.0058516" ixy="0" ixz="0" iyy="0.0055962" iyz="0" izz="0.0010716"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <box size="0.034 0.0245 0.213"/>
      </geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <box size="0.034 0.0245 0.213"/>
      </geometry>
    </collision>
  </link>
  <joint name="FL_thigh_joint" type="revolute">
    <origin xyz="0 0.08 0" rpy="0 0 0"/>
    <parent link="FL_hip"/>
    <child link="FL_thigh"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.6632251" upper="2.9670597" effort="23.7" velocity="30.1"/>
  </joint>
  <link name="FL_calf">
    <inertial>
      <origin xyz="0.006286 0.001307 -0.122269" rpy="0 0 0"/>
      <mass value="0.131"/>
      <inertia ixx="0.0029392" ixy="0" ixz="0" iyy="0.0029558" iyz="0" izz="3.0273e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <box size="0.016 0.016 0.213"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <box size="0.016 0.016 0.213"/>
      </geometry>
    </collision>
  </link>
  <joint name="FL_calf_joint" type="revolute">
    <origin xyz="0 0 -0.213" rpy="0 0 0"/>
    <parent link="FL_thigh"/>
    <child link="FL_calf"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.7227136" upper="-0.837758" effort="23.7" velocity="30.1"/>
  </joint>
  <link name="FL_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="9.6e-06" ixy="0" ixz="0" iyy="9.6e-06" iyz="0" izz="9.6e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
    </collision>
  </link>
  <joint name="FL_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.213" rpy="0 0 0"/>
    <parent link="FL_calf"/>
    <child link="FL_foot"/>
  </joint>

  <!-- RR leg -->
  <link name="RR_hip">
    <inertial>
      <origin xyz="0.00541 0.00074 6e-06" rpy="0 0 0"/>
      <mass value="0.591"/>
      <inertia ixx="0.00037427" ixy="0" ixz="0" iyy="0.00063592" iyz="0" izz="0.00045765"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.08 0" rpy="1.5707963267948966 0 0"/>
      <geometry>
        <cylinder radius="0.046" length="0.04"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 -0.08 0" rpy="1.5707963267948966 0 0"/>
      <geometry>
        <cylinder radius="0.046" length="0.04"/>
      </geometry>
    </collision>
  </link>
  <joint name="RR_hip_joint" type="revolute">
    <origin xyz="-0.1881 -0.04675 0" rpy="0 0 0"/>
    <parent link="trunk"/>
    <child link="RR_hip"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.0471976" upper="1.0471976" effort="23.7" velocity="30.1"/>
  </joint>
  <link name="RR_thigh">
    <inertial>
      <origin xyz="-0.003468 0.018947 -0.032736" rpy="0 0 0"/>
      <mass value="0.92"/>
      <inertia ixx="0.0058516" ixy="0" ixz="0" iyy="0.0055962" iyz="0" izz="0.0010716"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <box size="0.034 0.0245 0.213"/>
      </geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <box size="0.034 0.0245 0.213"/>
      </geometry>
    </collision>
  </link>
  <joint name="RR_thigh_joint" type="revolute">
    <origin xyz="0 -0.08 0" rpy="0 0 0"/>
    <parent link="RR_hip"/>
    <child link="RR_thigh"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.6632251" upper="2.9670597" effort="23.7" velocity="30.1"/>
  </joint>
  <link name="RR_calf">
    <inertial>
      <origin xyz="0.006286 0.001307 -0.122269" rpy="0 0 0"/>
      <mass value="0.131"/>
      <inertia ixx="0.0029392" ixy="0" ixz="0" iyy="0.0029558" iyz="0" izz="3.0273e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <box size="0.016 0.016 0.213"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <box size="0.016 0.016 0.213"/>
      </geometry>
    </collision>
  </link>
  <joint name="RR_calf_joint" type="revolute">
    <origin xyz="0 0 -0.213" rpy="0 0 0"/>
    <parent link="RR_thigh"/>
    <child link="RR_calf"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.7227136" upper="-0.837758" effort="23.7" velocity="30.1"/>
  </joint>
  <link name="RR_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="9.6e-06" ixy="0" ixz="0" iyy="9.6e-06" iyz="0" izz="9.6e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
    </collision>
  </link>
  <joint name="RR_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.213" rpy="0 0 0"/>
    <parent link="RR_calf"/>
    <child link="RR_foot"/>
  </joint>

  <!-- RL leg -->
  <link name="RL_hip">
    <inertial>
      <origin xyz="0.00541 -0.00074 6e-06" rpy="0 0 0"/>
      <mass value="0.591"/>
      <inertia ixx="0.00037427" ixy="0" ixz="0" iyy="0.00063592" iyz="0" izz="0.00045765"/>
    </inertial>
    <visual>
      <origin xyz="0 0.08 0" rpy="1.5707963267948966 0 0"/>
      <geometry>
        <cylinder radius="0.046" length="0.04"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0.08 0" rpy="1.5707963267948966 0 0"/>
      <geometry>
        <cylinder radius="0.046" length="0.04"/>
      </geometry>
    </collision>
  </link>
  <joint name="RL_hip_joint" type="revolute">
    <origin xyz="-0.1881 0.04675 0" rpy="0 0 0"/>
    <parent link="trunk"/>
    <child link="RL_hip"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.0471976" upper="1.0471976" effort="23.7" velocity="30.1"/>
  </joint>
  <link name="RL_thigh">
    <inertial>
      <origin xyz="-0.003468 -0.018947 -0.032736" rpy="0 0 0"/>
      <mass value="0.92"/>
      <inertia ixx="0.0058516" ixy="0" ixz="0" iyy="0.0055962" iyz="0" izz="0.0010716"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <box size="0.034 0.0245 0.213"/>
      </geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <box size="0.034 0.0245 0.213"/>
      </geometry>
    </collision>
  </link>
  <joint name="RL_thigh_joint" type="revolute">
    <origin xyz="0 0.08 0" rpy="0 0 0"/>
    <parent link="RL_hip"/>
    <child link="RL_thigh"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.6632251" upper="2.9670597" effort="23.7" velocity="30.1"/>
  </joint>
  <link name="RL_calf">
    <inertial>
      <origin xyz="0.006286 0.001307 -0.122269" rpy="0 0 0"/>
      <mass value="0.131"/>
      <inertia ixx="0.0029392" ixy="0" ixz="0" iyy="0.0029558" iyz="0" izz="3.0273e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <box size="0.016 0.016 0.213"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <box size="0.016 0.016 0.213"/>
      </geometry>
    </collision>
  </link>
  <joint name="RL_calf_joint" type="revolute">
    <origin xyz="0 0 -0.213" rpy="0 0 0"/>
    <parent link="RL_thigh"/>
    <child link="RL_calf"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.7227136" upper="-0.837758" effort="23.7" velocity="30.1"/>
  </joint>
  <link name="RL_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="9.6e-06" ixy="0" ixz="0" iyy="9.6e-06" iyz="0" izz="9.6e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
    </collision>
  </link>
  <joint name="RL_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.213" rpy="0 0 0"/>
    <parent link="RL_calf"/>
    <child link="RL_foot"/>
  </joint>

  <!-- ======================= Interbotix WidowX 250s ======================= -->
  <!-- inertias rotated into the link frames (inertial rpy 0); frame-only links carry 1e-6 kg -->
  <link name="arm_base_link">
    <inertial>
      <origin xyz="-0.0380446 0.000613892 0.0193354" rpy="0 0 0"/>
      <mass value="0.538736"/>
      <inertia ixx="0.0006921" ixy="1.635e-05" ixz="-4.642e-05" iyy="0.002115" iyz="6.998e-07" izz="0.002524"/>
    </inertial>
    <visual>
      <origin xyz="-0.0018 0 0.0358" rpy="0 0 0"/>
      <geometry>
        <box size="0.1565 0.153 0.0716"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="-0.0018 0 0.0358" rpy="0 0 0"/>
      <geometry>
        <box size="0.1565 0.153 0.0716"/>
      </geometry>
    </collision>
    <visual>
      <origin xyz="-0.1185 0 0.0185" rpy="0 0 0"/>
      <geometry>
        <box size="0.077 0.103 0.037"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="-0.1185 0 0.0185" rpy="0 0 0"/>
      <geometry>
        <box size="0.077 0.103 0.037"/>
      </geometry>
    </collision>
  </link>
  <joint name="widow_mount" type="fixed">
    <origin xyz="0.03 0 0.057" rpy="0 0 0"/>
    <parent link="trunk"/>
    <child link="arm_base_link"/>
  </joint>
  <link name="shoulder_link">
    <inertial>
      <origin xyz="2.23482e-05 4.14609e-05 0.0066287" rpy="0 0 0"/>
      <mass value="0.480879"/>
      <inertia ixx="0.0005557" ixy="-2.2e-09" ixz="-1.2245e-06" iyy="0.000379" iyz="-3.561e-07" izz="0.0005889"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0233" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.051" length="0.0525"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0233" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.051" length="0.0525"/>
      </geometry>
    </collision>
  </link>
  <joint name="widow_waist" type="revolute">
    <origin xyz="0 0 0.072" rpy="0 0 0"/>
    <parent link="arm_base_link"/>
    <child link="shoulder_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141582653589793" upper="3.141582653589793" effort="10" velocity="3.141592653589793"/>
  </joint>
  <link name="upper_arm_link">
    <inertial>
      <origin xyz="0.0171605 2.725e-07 0.191323" rpy="0 0 0"/>
      <mass value="0.430811"/>
      <inertia ixx="0.003587" ixy="1e-10" ixz="-0.0004272" iyy="0.003463" iyz="-2e-10" izz="0.0004566"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0928" rpy="0 0 0"/>
      <geometry>
        <box size="0.029 0.028 0.2144"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0928" rpy="0 0 0"/>
      <geometry>
        <box size="0.029 0.028 0.2144"/>
      </geometry>
    </collision>
    <visual>
      <origin xyz="0.0253 0 0.2343" rpy="0 0 0"/>
      <geometry>
        <box size="0.0714 0.1082 0.0685"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0.0253 0 0.2343" rpy="0 0 0"/>
      <geometry>
        <box size="0.0714 0.1082 0.0685"/>
      </geometry>
    </collision>
  </link>
  <joint name="widow_shoulder" type="revolute">
    <origin xyz="0 0 0.03865" rpy="0 0 0"/>
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.8849556" upper="1.9896753" effort="20" velocity="3.141592653589793"/>
  </joint>
  <link name="upper_forearm_link">
    <inertial>
      <origin xyz="0.107963 0.000115876 0" rpy="0 0 0"/>
      <mass value="0.234589"/>
      <inertia ixx="3.971e-05" ixy="2.3528e-06" ixz="0" iyy="0.0008878" iyz="0" izz="0.000888"/>
    </inertial>
    <visual>
      <origin xyz="0.0803 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.189 0.0425 0.0425"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0.0803 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.189 0.0425 0.0425"/>
      </geometry>
    </collision>
  </link>
  <joint name="widow_elbow" type="revolute">
    <origin xyz="0.04975 0 0.25" rpy="0 0 0"/>
    <parent link="upper_arm_link"/>
    <child link="upper_forearm_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.146755" upper="1.6057029" effort="15" velocity="3.141592653589793"/>
  </joint>
  <link name="lower_forearm_link">
    <inertial>
      <origin xyz="0.0374395 0.00522252 0" rpy="0 0 0"/>
      <mass value="0.220991"/>
      <inertia ixx="6.369e-05" ixy="2.292e-05" ixz="0" iyy="0.0001677" iyz="0" izz="0.0001834"/>
    </inertial>
    <visual>
      <origin xyz="0.041 0.0054 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.0907 0.0598 0.049"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0.041 0.0054 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.0907 0.0598 0.049"/>
      </geometry>
    </collision>
  </link>
  <joint name="widow_forearm_roll" type="revolute">
    <origin xyz="0.175 0 0" rpy="0 0 0"/>
    <parent link="upper_forearm_link"/>
    <child link="lower_forearm_link"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.141582653589793" upper="3.141582653589793" effort="2" velocity="3.141592653589793"/>
  </joint>
  <link name="wrist_link">
    <inertial>
      <origin xyz="0.04236 -1.0663e-05 0.010577" rpy="0 0 0"/>
      <mass value="0.084957"/>
      <inertia ixx="2.822e-05" ixy="-1.91e-08" ixz="-2.5481e-06" iyy="3.082e-05" iyz="2.3e-09" izz="3.152e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.0308 0 0.0077" rpy="0 0 0"/>
      <geometry>
        <box size="0.0684 0.044 0.0553"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0.0308 0 0.0077" rpy="0 0 0"/>
      <geometry>
        <box size="0.0684 0.044 0.0553"/>
      </geometry>
    </collision>
  </link>
  <joint name="widow_wrist_angle" type="revolute">
    <origin xyz="0.075 0 0" rpy="0 0 0"/>
    <parent link="lower_forearm_link"/>
    <child link="wrist_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.7453293" upper="2.146755" effort="5" velocity="3.141592653589793"/>
  </joint>
  <link name="gripper_link">
    <inertial>
      <origin xyz="0.021631 2.516e-07 0.01141" rpy="0 0 0"/>
      <mass value="0.072885"/>
      <inertia ixx="1.836e-05" ixy="0" ixz="-4.34e-07" iyy="2.537e-05" iyz="0" izz="1.674e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.0215 0 0.0077" rpy="0 0 0"/>
      <geometry>
        <box size="0.043 0.04 0.0553"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0.0215 0 0.0077" rpy="0 0 0"/>
      <geometry>
        <box size="0.043 0.04 0.0553"/>
      </geometry>
    </collision>
  </link>
  <joint name="widow_wrist_rotate" type="revolute">
    <origin xyz="0.065 0 0" rpy="0 0 0"/>
    <parent link="wrist_link"/>
    <child link="gripper_link"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.141582653589793" upper="3.141582653589793" effort="1" velocity="3.141592653589793"/>
  </joint>
  <!-- frame only -->
  <link name="ee_arm_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1e-06"/>
      <inertia ixx="1e-09" ixy="0" ixz="0" iyy="1e-09" iyz="0" izz="1e-09"/>
    </inertial>
  </link>
  <joint name="ee_arm" type="fixed">
    <origin xyz="0.043 0 0" rpy="0 0 0"/>
    <parent link="gripper_link"/>
    <child link="ee_arm_link"/>
  </joint>
  <!-- servo horn, welded (no geometry: it lies inside the gripper) -->
  <link name="gripper_prop_link">
    <inertial>
      <origin xyz="0.000846 -1.6817e-06 4.2e-05" rpy="0 0 0"/>
      <mass value="0.00434"/>
      <inertia ixx="1.1156e-06" ixy="0" ixz="4e-10" iyy="5.923e-07" iyz="3.195e-07" izz="5.743e-07"/>
    </inertial>
  </link>
  <joint name="gripper_prop" type="fixed">
    <origin xyz="0.0055 0 0" rpy="0 0 0"/>
    <parent link="ee_arm_link"/>
    <child link="gripper_prop_link"/>
  </joint>
  <link name="gripper_bar_link">
    <inertial>
      <origin xyz="0.009687 8.177e-07 0.004962" rpy="0 0 0"/>
      <mass value="0.034199"/>
      <inertia ixx="2.843e-05" ixy="8e-10" ixz="1.3889e-06" iyy="7.4125e-06" iyz="-6e-10" izz="2.86e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.014 0 0.0107" rpy="0 0 0"/>
      <geometry>
        <box size="0.028 0.1035 0.0493"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0.014 0 0.0107" rpy="0 0 0"/>
      <geometry>
        <box size="0.028 0.1035 0.0493"/>
      </geometry>
    </collision>
  </link>
  <joint name="gripper_bar" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="ee_arm_link"/>
    <child link="gripper_bar_link"/>
  </joint>
  <!-- frame only: finger slide origin -->
  <link name="fingers_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1e-06"/>
      <inertia ixx="1e-09" ixy="0" ixz="0" iyy="1e-09" iyz="0" izz="1e-09"/>
    </inertial>
  </link>
  <joint name="ee_bar" type="fixed">
    <origin xyz="0.023 0 0" rpy="0 0 0"/>
    <parent link="gripper_bar_link"/>
    <child link="fingers_link"/>
  </joint>
  <link name="left_finger_link">
    <inertial>
      <origin xyz="0.013816 0 0" rpy="0 0 0"/>
      <mass value="0.016246"/>
      <inertia ixx="1.5506e-06" ixy="4.56e-07" ixz="0" iyy="4.731e-06" iyz="0" izz="3.7467e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.0155 -0.003 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.0553 0.016 0.029"/>
      </geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.0155 -0.003 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.0553 0.016 0.029"/>
      </geometry>
    </collision>
  </link>
  <joint name="widow_left_finger" type="prismatic">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="fingers_link"/>
    <child link="left_finger_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.015" upper="0.037" effort="5" velocity="1"/>
  </joint>
  <link name="right_finger_link">
    <inertial>
      <origin xyz="0.013816 0 0" rpy="0 0 0"/>
      <mass value="0.016246"/>
      <inertia ixx="1.5506e-06" ixy="4.56e-07" ixz="0" iyy="4.731e-06" iyz="0" izz="3.7467e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.0155 0.003 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.0553 0.016 0.029"/>
      </geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.0155 0.003 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.0553 0.016 0.029"/>
      </geometry>
    </collision>
  </link>
  <!-- no mimic tag: the simulator holds both fingers with their own PD -->
  <joint name="widow_right_finger" type="prismatic">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="fingers_link"/>
    <child link="right_finger_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.037" upper="-0.015" effort="5" velocity="1"/>
  </joint>
  <!-- end-effector frame -->
  <link name="ee_gripper_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1e-06"/>
      <inertia ixx="1e-09" ixy="0" ixz="0" iyy="1e-09" iyz="0" izz="1e-09"/>
    </inertial>
  </link>
  <joint name="ee_gripper" type="fixed">
    <origin xyz="0.027575 0 0" rpy="0 0 0"/>
    <parent link="fingers_link"/>
    <child link="ee_gripper_link"/>
  </joint>
</robot>
