<mujoco>
  <default>
    <default class="legs"><joint damping="2"/></default>
  </default>
</mujoco>
