<!-- curio's model of the DeepMind Control Suite ball_in_cup (facts: docs/tasks.md §14.5): a U-shaped
     cup of five capsules on two sprung, damped slides (5 N motors), a ball on two free slides tied to
     the cup's bottom by a string of at most 0.3 m; planar, contacts on -->
<mujoco model="dmc_ball_in_cup">
  <option timestep="0.002"/>
  <default>
    <motor ctrllimited="true" ctrlrange="-1 1" gear="5"/>
    <default class="cup">
      <joint type="slide" damping="3" stiffness="20"/>
      <geom type="capsule" size="0.008"/>
    </default>
  </default>
  <worldbody>
    <geom name="ground" type="plane" size="0.6 0.2 10"/>
    <body name="cup" pos="0 0 0.6" childclass="cup">
      <joint name="cup_x" axis="1 0 0"/>
      <joint name="cup_z" axis="0 0 1"/>
      <geom name="cup_wall_left" fromto="-0.05 0 0 -0.05 0 -0.075"/>
      <geom name="cup_chamfer_left" fromto="-0.05 0 -0.075 -0.025 0 -0.1"/>
      <geom name="cup_bottom" fromto="-0.025 0 -0.1 0.025 0 -0.1"/>
      <geom name="cup_chamfer_right" fromto="0.025 0 -0.1 0.05 0 -0.075"/>
      <geom name="cup_wall_right" fromto="0.05 0 -0.075 0.05 0 0"/>
      <site name="cup" pos="0 0 -0.108" size="0.005"/>
      <site name="target" type="box" pos="0 0 -0.05" size="0.05 0.006 0.05" group="4"/>
    </body>
    <body name="ball" pos="0 0 0.2">
      <joint name="ball_x" type="slide" axis="1 0 0"/>
      <joint name="ball_z" type="slide" axis="0 0 1"/>
      <geom name="ball" type="sphere" size="0.025"/>
      <site name="ball" size="0.005"/>
    </body>
  </worldbody>
  <tendon>
    <spatial name="string" limited="true" range="0 0.3" width="0.003">
      <site site="ball"/>
      <site site="cup"/>
    </spatial>
  </tendon>
  <actuator>
    <motor name="x" joint="cup_x"/>
    <motor name="z" joint="cup_z"/>
  </actuator>
</mujoco>
