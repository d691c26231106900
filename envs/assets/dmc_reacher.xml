<!-- curio's model of the DeepMind Control Suite reacher (facts: docs/tasks.md §14.6): a planar two-link
     arm (0.12 m and 0.1 m capsules, a finger 0.12 m beyond the wrist) with 0.05 N m motors; contacts
     off. The target geom is decoration: the task keeps each env's target in its mjData userdata -->
<mujoco model="dmc_reacher">
  <option timestep="0.02">
    <flag contact="disable"/>
  </option>
  <size nuserdata="2"/>
  <default>
    <joint type="hinge" axis="0 0 1" damping="0.01"/>
    <motor gear="0.05" ctrllimited="true" ctrlrange="-1 1"/>
  </default>
  <worldbody>
    <geom name="ground" type="plane" size="0.3 0.3 10"/>
    <geom name="root" type="cylinder" fromto="0 0 0 0 0 0.02" size="0.011"/>
    <geom name="target" type="sphere" pos="0 -0.125 0.01" size="0.015"/>
    <body name="arm" pos="0 0 0.01">
      <geom name="arm" type="capsule" fromto="0 0 0 0.12 0 0" size="0.01"/>
      <joint name="shoulder"/>
      <body name="hand" pos="0.12 0 0">
        <geom name="hand" type="capsule" fromto="0 0 0 0.1 0 0" size="0.01"/>
        <joint name="wrist" limited="true" range="-160 160"/>
        <body name="finger" pos="0.12 0 0">
          <geom name="finger" type="sphere" size="0.01"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="shoulder" joint="shoulder"/>
    <motor name="wrist" joint="wrist"/>
  </actuator>
</mujoco>
