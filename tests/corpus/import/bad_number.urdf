<robot name="two_links">
  <link name="torso">
    <inertial><origin xyz="0 0 0.1"/><mass value="2"/></inertial>
    <collision><origin xyz="0 0 0.1"/><geometry><sphere radius="0.1"/></geometry></collision>
    <visual><geometry><sphere radius="0.1"/></geometry></visual>
  </link>
  <link name="leg"><inertial><origin xyz="0 0 -0.2"/><mass value="1"/></inertial>
    <collision><origin xyz="0 0 x"/><geometry><box size="0.1 0.1 0.4"/></geometry></collision>
  </link>
  <joint name="hip" type="revolute">
    <parent link="torso"/><child link="leg"/>
    <origin xyz="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="0.5" effort="30" velocity="1"/>
  </joint>
</robot>
