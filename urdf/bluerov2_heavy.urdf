<?xml version="1.0"?>
<!-- BlueROV2 Heavy (Blue Robotics). Link frame = CO (the CG), body FLU (REP-103). Sizes: frame about
     0.46 x 0.58 x 0.38 m (shared/reference/bluerov2-heavy.md). The collision boxes (side panels, cross
     bars, skids, buoyancy foam, tubes, thruster guards) are the contact geometry and give the free
     surface its hull extent: 0.20 m below the CO to 0.18 m above it (height 0.38 m). Thruster guards
     sit at the thruster positions of vehicles/bluerov2_heavy.yaml. The inertial block is generated
     from the vehicle file at load time (one source of truth); this copy is kept equal to it. -->
<robot name="bluerov2_heavy">
  <material name="frame"><color rgba="0.05 0.05 0.06 1"/></material>
  <material name="foam"><color rgba="0.05 0.3 0.8 1"/></material>
  <material name="guard"><color rgba="0.1 0.1 0.12 1"/></material>
  <material name="thruster"><color rgba="0.2 0.45 0.9 1"/></material>
  <material name="tube"><color rgba="0.78 0.8 0.82 1"/></material>
  <material name="dome"><color rgba="0.55 0.75 0.85 1"/></material>
  <material name="light"><color rgba="1.0 0.95 0.8 1"/></material>
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="13.5"/>
      <inertia ixx="0.26" ixy="0" ixz="0" iyy="0.23" iyz="0" izz="0.37"/>
    </inertial>
    <visual name="panel_port">
      <origin xyz="0 0.28 -0.01" rpy="0 0 0"/>
      <geometry><box size="0.46 0.012 0.3"/></geometry>
      <material name="frame"/>
    </visual>
    <visual name="panel_stbd">
      <origin xyz="0 -0.28 -0.01" rpy="0 0 0"/>
      <geometry><box size="0.46 0.012 0.3"/></geometry>
      <material name="frame"/>
    </visual>
    <visual name="foam_centre">
      <origin xyz="0 0 0.135" rpy="0 0 0"/>
      <geometry><box size="0.42 0.32 0.09"/></geometry>
      <material name="foam"/>
    </visual>
    <visual name="foam_port">
      <origin xyz="0 0.218 0.135" rpy="0 0 0"/>
      <geometry><box size="0.12 0.12 0.09"/></geometry>
      <material name="foam"/>
    </visual>
    <visual name="foam_stbd">
      <origin xyz="0 -0.218 0.135" rpy="0 0 0"/>
      <geometry><box size="0.12 0.12 0.09"/></geometry>
      <material name="foam"/>
    </visual>
    <visual name="crossbar_fwd">
      <origin xyz="0.2 0 -0.12" rpy="0 0 0"/>
      <geometry><box size="0.012 0.55 0.06"/></geometry>
      <material name="frame"/>
    </visual>
    <visual name="crossbar_aft">
      <origin xyz="-0.2 0 -0.12" rpy="0 0 0"/>
      <geometry><box size="0.012 0.55 0.06"/></geometry>
      <material name="frame"/>
    </visual>
    <visual name="skid_port">
      <origin xyz="0 0.2 -0.185" rpy="0 0 0"/>
      <geometry><box size="0.44 0.03 0.03"/></geometry>
      <material name="frame"/>
    </visual>
    <visual name="skid_stbd">
      <origin xyz="0 -0.2 -0.185" rpy="0 0 0"/>
      <geometry><box size="0.44 0.03 0.03"/></geometry>
      <material name="frame"/>
    </visual>
    <visual name="guard_5">
      <origin xyz="0.12 -0.218 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 0.07"/></geometry>
      <material name="guard"/>
    </visual>
    <visual name="guard_6">
      <origin xyz="0.12 0.218 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 0.07"/></geometry>
      <material name="guard"/>
    </visual>
    <visual name="guard_7">
      <origin xyz="-0.12 -0.218 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 0.07"/></geometry>
      <material name="guard"/>
    </visual>
    <visual name="guard_8">
      <origin xyz="-0.12 0.218 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 0.07"/></geometry>
      <material name="guard"/>
    </visual>
    <visual name="guard_1">
      <origin xyz="0.156 -0.111 -0.085" rpy="0 0 0.785398"/>
      <geometry><box size="0.09 0.09 0.09"/></geometry>
      <material name="guard"/>
    </visual>
    <visual name="guard_2">
      <origin xyz="0.156 0.111 -0.085" rpy="0 0 -0.785398"/>
      <geometry><box size="0.09 0.09 0.09"/></geometry>
      <material name="guard"/>
    </visual>
    <visual name="guard_3">
      <origin xyz="-0.156 -0.111 -0.085" rpy="0 0 2.35619"/>
      <geometry><box size="0.09 0.09 0.09"/></geometry>
      <material name="guard"/>
    </visual>
    <visual name="guard_4">
      <origin xyz="-0.156 0.111 -0.085" rpy="0 0 -2.35619"/>
      <geometry><box size="0.09 0.09 0.09"/></geometry>
      <material name="guard"/>
    </visual>
    <visual name="electronics_tube">
      <origin xyz="0 0 0.02" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.057" length="0.3"/></geometry>
      <material name="tube"/>
    </visual>
    <visual name="battery_tube">
      <origin xyz="0 0 -0.1" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.045" length="0.25"/></geometry>
      <material name="tube"/>
    </visual>
    <visual name="thruster_5">
      <origin xyz="0.12 -0.218 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.07"/></geometry>
      <material name="thruster"/>
    </visual>
    <visual name="thruster_6">
      <origin xyz="0.12 0.218 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.07"/></geometry>
      <material name="thruster"/>
    </visual>
    <visual name="thruster_7">
      <origin xyz="-0.12 -0.218 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.07"/></geometry>
      <material name="thruster"/>
    </visual>
    <visual name="thruster_8">
      <origin xyz="-0.12 0.218 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.07"/></geometry>
      <material name="thruster"/>
    </visual>
    <visual name="thruster_1">
      <origin xyz="0.156 -0.111 -0.085" rpy="0 1.5708 0.785398"/>
      <geometry><cylinder radius="0.045" length="0.08"/></geometry>
      <material name="thruster"/>
    </visual>
    <visual name="thruster_2">
      <origin xyz="0.156 0.111 -0.085" rpy="0 1.5708 -0.785398"/>
      <geometry><cylinder radius="0.045" length="0.08"/></geometry>
      <material name="thruster"/>
    </visual>
    <visual name="thruster_3">
      <origin xyz="-0.156 -0.111 -0.085" rpy="0 1.5708 2.35619"/>
      <geometry><cylinder radius="0.045" length="0.08"/></geometry>
      <material name="thruster"/>
    </visual>
    <visual name="thruster_4">
      <origin xyz="-0.156 0.111 -0.085" rpy="0 1.5708 -2.35619"/>
      <geometry><cylinder radius="0.045" length="0.08"/></geometry>
      <material name="thruster"/>
    </visual>
    <visual name="camera_dome">
      <origin xyz="0.15 0 0.02" rpy="0 0 0"/>
      <geometry><sphere radius="0.057"/></geometry>
      <material name="dome"/>
    </visual>
    <visual name="light_port_1">
      <origin xyz="0.215 0.16 0.05" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.02" length="0.03"/></geometry>
      <material name="light"/>
    </visual>
    <visual name="light_port_2">
      <origin xyz="0.215 0.16 -0.05" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.02" length="0.03"/></geometry>
      <material name="light"/>
    </visual>
    <visual name="light_stbd_1">
      <origin xyz="0.215 -0.16 0.05" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.02" length="0.03"/></geometry>
      <material name="light"/>
    </visual>
    <visual name="light_stbd_2">
      <origin xyz="0.215 -0.16 -0.05" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.02" length="0.03"/></geometry>
      <material name="light"/>
    </visual>
    <!-- collision: frame, foam, tubes and thruster guards -->
    <collision name="panel_port">
      <origin xyz="0 0.28 -0.01" rpy="0 0 0"/>
      <geometry><box size="0.46 0.012 0.3"/></geometry>
    </collision>
    <collision name="panel_stbd">
      <origin xyz="0 -0.28 -0.01" rpy="0 0 0"/>
      <geometry><box size="0.46 0.012 0.3"/></geometry>
    </collision>
    <collision name="foam_centre">
      <origin xyz="0 0 0.135" rpy="0 0 0"/>
      <geometry><box size="0.42 0.32 0.09"/></geometry>
    </collision>
    <collision name="foam_port">
      <origin xyz="0 0.218 0.135" rpy="0 0 0"/>
      <geometry><box size="0.12 0.12 0.09"/></geometry>
    </collision>
    <collision name="foam_stbd">
      <origin xyz="0 -0.218 0.135" rpy="0 0 0"/>
      <geometry><box size="0.12 0.12 0.09"/></geometry>
    </collision>
    <collision name="crossbar_fwd">
      <origin xyz="0.2 0 -0.12" rpy="0 0 0"/>
      <geometry><box size="0.012 0.55 0.06"/></geometry>
    </collision>
    <collision name="crossbar_aft">
      <origin xyz="-0.2 0 -0.12" rpy="0 0 0"/>
      <geometry><box size="0.012 0.55 0.06"/></geometry>
    </collision>
    <collision name="skid_port">
      <origin xyz="0 0.2 -0.185" rpy="0 0 0"/>
      <geometry><box size="0.44 0.03 0.03"/></geometry>
    </collision>
    <collision name="skid_stbd">
      <origin xyz="0 -0.2 -0.185" rpy="0 0 0"/>
      <geometry><box size="0.44 0.03 0.03"/></geometry>
    </collision>
    <collision name="guard_5">
      <origin xyz="0.12 -0.218 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 0.07"/></geometry>
    </collision>
    <collision name="guard_6">
      <origin xyz="0.12 0.218 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 0.07"/></geometry>
    </collision>
    <collision name="guard_7">
      <origin xyz="-0.12 -0.218 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 0.07"/></geometry>
    </collision>
    <collision name="guard_8">
      <origin xyz="-0.12 0.218 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 0.07"/></geometry>
    </collision>
    <collision name="guard_1">
      <origin xyz="0.156 -0.111 -0.085" rpy="0 0 0.785398"/>
      <geometry><box size="0.09 0.09 0.09"/></geometry>
    </collision>
    <collision name="guard_2">
      <origin xyz="0.156 0.111 -0.085" rpy="0 0 -0.785398"/>
      <geometry><box size="0.09 0.09 0.09"/></geometry>
    </collision>
    <collision name="guard_3">
      <origin xyz="-0.156 -0.111 -0.085" rpy="0 0 2.35619"/>
      <geometry><box size="0.09 0.09 0.09"/></geometry>
    </collision>
    <collision name="guard_4">
      <origin xyz="-0.156 0.111 -0.085" rpy="0 0 -2.35619"/>
      <geometry><box size="0.09 0.09 0.09"/></geometry>
    </collision>
    <collision name="electronics_tube">
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.3 0.115 0.115"/></geometry>
    </collision>
    <collision name="battery_tube">
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry><box size="0.25 0.09 0.09"/></geometry>
    </collision>
  </link>
</robot>
