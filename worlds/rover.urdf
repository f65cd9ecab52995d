<?xml version="1.0"?>
<!-- The deployment rover as the recording draws it (visual only: the simulation moves the
     rover's base kinematically and simulates only the arm, the geophones and the soil).
     Frame: base_link on the ground under the arm's base, x forward, y left, z up (m). The
     deck is at z = 0.25 (bodies.DECK_HEIGHT_M), where the arm stands; the geophone rack
     holds its slots' docking faces at y = +-0.45, z = 0.18 (sim/scene.py RACK_SLOTS); the
     mast camera stands 1.0 m above the deck and 0.4 m to the left (the CameraImage model's
     default mast_height_m and mast_left_m). Sizes are illustrative. -->
<robot name="rover">
  <material name="body"><color rgba="0.85 0.85 0.8 1"/></material>
  <material name="wheel"><color rgba="0.2 0.2 0.2 1"/></material>
  <material name="rack"><color rgba="0.45 0.5 0.6 1"/></material>
  <material name="lens"><color rgba="0.1 0.1 0.3 1"/></material>
  <link name="base_link"/>
  <link name="chassis">
    <visual><geometry><box size="1.0 0.84 0.15"/></geometry><material name="body"/></visual>
  </link>
  <joint name="base_to_chassis" type="fixed">
    <parent link="base_link"/><child link="chassis"/><origin xyz="-0.25 0 0.175"/>
  </joint>
  <link name="wheel_front_left">
    <visual><origin rpy="1.5708 0 0"/><geometry><cylinder radius="0.12" length="0.1"/></geometry>
      <material name="wheel"/></visual>
  </link>
  <joint name="chassis_to_wheel_front_left" type="fixed">
    <parent link="chassis"/><child link="wheel_front_left"/><origin xyz="0.45 0.56 -0.055"/>
  </joint>
  <link name="wheel_front_right">
    <visual><origin rpy="1.5708 0 0"/><geometry><cylinder radius="0.12" length="0.1"/></geometry>
      <material name="wheel"/></visual>
  </link>
  <joint name="chassis_to_wheel_front_right" type="fixed">
    <parent link="chassis"/><child link="wheel_front_right"/><origin xyz="0.45 -0.56 -0.055"/>
  </joint>
  <link name="wheel_rear_left">
    <visual><origin rpy="1.5708 0 0"/><geometry><cylinder radius="0.12" length="0.1"/></geometry>
      <material name="wheel"/></visual>
  </link>
  <joint name="chassis_to_wheel_rear_left" type="fixed">
    <parent link="chassis"/><child link="wheel_rear_left"/><origin xyz="-0.4 0.56 -0.055"/>
  </joint>
  <link name="wheel_rear_right">
    <visual><origin rpy="1.5708 0 0"/><geometry><cylinder radius="0.12" length="0.1"/></geometry>
      <material name="wheel"/></visual>
  </link>
  <joint name="chassis_to_wheel_rear_right" type="fixed">
    <parent link="chassis"/><child link="wheel_rear_right"/><origin xyz="-0.4 -0.56 -0.055"/>
  </joint>
  <link name="rack_left">
    <visual><geometry><box size="0.45 0.08 0.02"/></geometry><material name="rack"/></visual>
  </link>
  <joint name="base_to_rack_left" type="fixed">
    <parent link="base_link"/><child link="rack_left"/><origin xyz="0.05 0.45 0.12"/>
  </joint>
  <link name="rack_right">
    <visual><geometry><box size="0.45 0.08 0.02"/></geometry><material name="rack"/></visual>
  </link>
  <joint name="base_to_rack_right" type="fixed">
    <parent link="base_link"/><child link="rack_right"/><origin xyz="0.05 -0.45 0.12"/>
  </joint>
  <link name="mast">
    <visual><geometry><cylinder radius="0.025" length="1.0"/></geometry><material name="body"/>
    </visual>
  </link>
  <joint name="base_to_mast" type="fixed">
    <parent link="base_link"/><child link="mast"/><origin xyz="0 0.4 0.75"/>
  </joint>
  <link name="mast_camera">
    <visual><geometry><box size="0.08 0.16 0.08"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0.045 0 0"/><geometry><box size="0.01 0.05 0.05"/></geometry>
      <material name="lens"/></visual>
  </link>
  <joint name="mast_to_camera" type="fixed">
    <parent link="mast"/><child link="mast_camera"/><origin xyz="0 0 0.5"/>
  </joint>
</robot>
