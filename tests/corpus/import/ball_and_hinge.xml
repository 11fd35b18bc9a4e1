<mujoco model="small">
  <include file="parts/legs.xml"/>
  <worldbody>
    <geom name="floor" type="plane" size="10 10 0.1"/>
    <body name="torso" pos="0 0 1">
      <freejoint/>
      <geom type="sphere" size="0.1" density="500"/>
      <body name="leg" pos="0 0 -0.1">
        <joint name="knee" axis="0 -1 0" range="-60 30" class="legs"/>
        <joint name="twist" type="ball"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.4" size="0.05"/>
      </body>
    </body>
  </worldbody>
</mujoco>
