<?xml version="1.0"?>
<!-- ROV Minerva (SUB-Fighter 7500). Link frame = CO, body FLU (REP-103).
     The inertial block is the vehicle file vehicles/minerva.yaml converted to the COG and FLU;
     bulletrov regenerates it from the vehicle file at load time (one source of truth) and a test
     checks that this copy agrees. -->
<robot name="minerva">
  <material name="frame"><color rgba="0.15 0.15 0.15 1"/></material>
  <material name="float"><color rgba="1.0 0.78 0.05 1"/></material>
  <material name="pod"><color rgba="0.6 0.6 0.65 1"/></material>
  <material name="thruster"><color rgba="0.1 0.1 0.1 1"/></material>
  <material name="camera"><color rgba="0.3 0.3 0.35 1"/></material>
  <material name="light"><color rgba="0.9 0.9 0.8 1"/></material>
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="460.0"/>
      <inertia ixx="94.91" ixy="0" ixz="0" iyy="93.67" iyz="0" izz="50.31"/>
    </inertial>
    <visual name="skid_port">
      <origin xyz="0 0.38 -0.36" rpy="0 0 0"/>
      <geometry><box size="1.4 0.05 0.08"/></geometry>
      <material name="frame"/>
    </visual>
    <visual name="rail_port">
      <origin xyz="0 0.38 0.1" rpy="0 0 0"/>
      <geometry><box size="1.3 0.04 0.04"/></geometry>
      <material name="frame"/>
    </visual>
    <visual name="post_port_fwd">
      <origin xyz="0.6 0.38 -0.13" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.46"/></geometry>
      <material name="frame"/>
    </visual>
    <visual name="post_port_aft">
      <origin xyz="-0.6 0.38 -0.13" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.46"/></geometry>
      <material name="frame"/>
    </visual>
    <visual name="skid_stbd">
      <origin xyz="0 -0.38 -0.36" rpy="0 0 0"/>
      <geometry><box size="1.4 0.05 0.08"/></geometry>
      <material name="frame"/>
    </visual>
    <visual name="rail_stbd">
      <origin xyz="0 -0.38 0.1" rpy="0 0 0"/>
      <geometry><box size="1.3 0.04 0.04"/></geometry>
      <material name="frame"/>
    </visual>
    <visual name="post_stbd_fwd">
      <origin xyz="0.6 -0.38 -0.13" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.46"/></geometry>
      <material name="frame"/>
    </visual>
    <visual name="post_stbd_aft">
      <origin xyz="-0.6 -0.38 -0.13" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.46"/></geometry>
      <material name="frame"/>
    </visual>
    <visual name="crossbar_fwd">
      <origin xyz="0.6 0 -0.36" rpy="0 0 0"/>
      <geometry><box size="0.04 0.8 0.04"/></geometry>
      <material name="frame"/>
    </visual>
    <visual name="crossbar_aft">
      <origin xyz="-0.6 0 -0.36" rpy="0 0 0"/>
      <geometry><box size="0.04 0.8 0.04"/></geometry>
      <material name="frame"/>
    </visual>
    <visual name="buoyancy_block">
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <geometry><box size="1.36 0.82 0.3"/></geometry>
      <material name="float"/>
    </visual>
    <visual name="electronics_pod">
      <origin xyz="-0.05 0 -0.18" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.12" length="0.8"/></geometry>
      <material name="pod"/>
    </visual>
    <visual name="thruster_1">
      <origin xyz="0.166 0 0.0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.12" length="0.22"/></geometry>
      <material name="thruster"/>
    </visual>
    <visual name="thruster_2">
      <origin xyz="0.0 -0.2 0.0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.12" length="0.22"/></geometry>
      <material name="thruster"/>
    </visual>
    <visual name="thruster_3">
      <origin xyz="0.0 0.2 0.0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.12" length="0.22"/></geometry>
      <material name="thruster"/>
    </visual>
    <visual name="thruster_4">
      <origin xyz="-0.5 0.252 0.0" rpy="0 1.5707963 0.1745329"/>
      <geometry><cylinder radius="0.12" length="0.22"/></geometry>
      <material name="thruster"/>
    </visual>
    <visual name="thruster_5">
      <origin xyz="-0.5 -0.252 0.0" rpy="0 1.5707963 -0.1745329"/>
      <geometry><cylinder radius="0.12" length="0.22"/></geometry>
      <material name="thruster"/>
    </visual>
    <visual name="camera_housing">
      <origin xyz="0.62 0 -0.1" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.07" length="0.2"/></geometry>
      <material name="camera"/>
    </visual>
    <visual name="light_port">
      <origin xyz="0.66 0.25 0.02" rpy="0 0 0"/>
      <geometry><box size="0.06 0.1 0.06"/></geometry>
      <material name="light"/>
    </visual>
    <visual name="light_stbd">
      <origin xyz="0.66 -0.25 0.02" rpy="0 0 0"/>
      <geometry><box size="0.06 0.1 0.06"/></geometry>
      <material name="light"/>
    </visual>
    <!-- collision: the open frame (skids, posts, crossbars, rails) and the buoyancy block -->
    <collision name="skid_port">
      <origin xyz="0 0.38 -0.36" rpy="0 0 0"/>
      <geometry><box size="1.4 0.05 0.08"/></geometry>
    </collision>
    <collision name="rail_port">
      <origin xyz="0 0.38 0.1" rpy="0 0 0"/>
      <geometry><box size="1.3 0.04 0.04"/></geometry>
    </collision>
    <collision name="post_port_fwd">
      <origin xyz="0.6 0.38 -0.13" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.46"/></geometry>
    </collision>
    <collision name="post_port_aft">
      <origin xyz="-0.6 0.38 -0.13" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.46"/></geometry>
    </collision>
    <collision name="skid_stbd">
      <origin xyz="0 -0.38 -0.36" rpy="0 0 0"/>
      <geometry><box size="1.4 0.05 0.08"/></geometry>
    </collision>
    <collision name="rail_stbd">
      <origin xyz="0 -0.38 0.1" rpy="0 0 0"/>
      <geometry><box size="1.3 0.04 0.04"/></geometry>
    </collision>
    <collision name="post_stbd_fwd">
      <origin xyz="0.6 -0.38 -0.13" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.46"/></geometry>
    </collision>
    <collision name="post_stbd_aft">
      <origin xyz="-0.6 -0.38 -0.13" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.46"/></geometry>
    </collision>
    <collision name="crossbar_fwd">
      <origin xyz="0.6 0 -0.36" rpy="0 0 0"/>
      <geometry><box size="0.04 0.8 0.04"/></geometry>
    </collision>
    <collision name="crossbar_aft">
      <origin xyz="-0.6 0 -0.36" rpy="0 0 0"/>
      <geometry><box size="0.04 0.8 0.04"/></geometry>
    </collision>
    <collision name="buoyancy_block">
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <geometry><box size="1.36 0.82 0.3"/></geometry>
    </collision>
  </link>
</robot>
