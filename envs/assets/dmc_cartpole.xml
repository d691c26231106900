<!-- curio's model of the DeepMind Control Suite cartpole (facts: docs/tasks.md §14.3): a 1 kg cart on a
     soft-limited slider, a 0.1 kg 1 m capsule pole on a hinge at the cart's centre, a 10 N motor -->
<mujoco model="dmc_cartpole">
  <option timestep="0.01" integrator="RK4">
    <flag contact="disable" energy="enable"/>
  </option>
  <default>
    <default class="pole">
      <joint type="hinge" axis="0 1 0" damping="2e-6"/>
      <geom type="capsule" fromto="0 0 0 0 0 1" size="0.045" mass="0.1"/>
    </default>
  </default>
  <worldbody>
    <geom name="floor" type="plane" pos="0 0 -0.05" size="4 4 0.2"/>
    <geom name="rail_left" type="capsule" fromto="-2 0.07 1 2 0.07 1" size="0.02"/>
    <geom name="rail_right" type="capsule" fromto="-2 -0.07 1 2 -0.07 1" size="0.02"/>
    <body name="cart" pos="0 0 1">
      <joint name="slider" type="slide" axis="1 0 0" limited="true" range="-1.8 1.8" solreflimit="0.08 1" damping="5e-4"/>
      <geom name="cart" type="box" size="0.2 0.15 0.1" mass="1"/>
      <body name="pole_1" childclass="pole">
        <joint name="hinge_1"/>
        <geom name="pole_1"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="slide" joint="slider" gear="10" ctrllimited="true" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
