<?xml version="1.0"?>
<!-- The paper's 7-joint S-R-S arm (Table 1) as URDF: joint i sits at DH frame i-1; capsules O-S, S-E1, E1-E2, E2-W, W-T of radius 0.2 m. -->
<robot name="paper_srs">
  <link name="base"/>
  <link name="link1">
    <collision><origin xyz="0 0 0.5885" rpy="0 0 0"/><geometry><cylinder radius="0.2" length="1.177"/></geometry></collision>
  </link>
  <link name="link2"/>
  <link name="link3">
    <collision><origin xyz="0 0 1.465" rpy="0 0 0"/><geometry><cylinder radius="0.2" length="2.93"/></geometry></collision>
  </link>
  <link name="link4">
    <collision><origin xyz="0 0 0.275" rpy="0 0 0"/><geometry><cylinder radius="0.2" length="0.55"/></geometry></collision>
  </link>
  <link name="link5">
    <collision><origin xyz="0 0 1.465" rpy="0 0 0"/><geometry><cylinder radius="0.2" length="2.93"/></geometry></collision>
  </link>
  <link name="link6"/>
  <link name="link7">
    <collision><origin xyz="0 0 0.5885" rpy="0 0 0"/><geometry><cylinder radius="0.2" length="1.177"/></geometry></collision>
  </link>
  <link name="tool"/>
  <joint name="joint1" type="continuous">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 1.177" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="joint3" type="continuous">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="joint4" type="continuous">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0 2.93" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="joint5" type="continuous">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0.55" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="joint6" type="continuous">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0 2.93" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="joint7" type="continuous">
    <parent link="link6"/>
    <child link="link7"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="tool" type="fixed">
    <parent link="link7"/>
    <child link="tool"/>
    <origin xyz="0 0 1.177" rpy="0 0 0"/>
  </joint>
</robot>
