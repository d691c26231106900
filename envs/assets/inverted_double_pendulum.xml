<!-- InvertedDoublePendulum (Gymnasium v4 semantics), written for curio from the facts in docs/tasks.md §8.
     A cart (slide x, limited) carrying two stacked poles (unlimited hinges about y), a site "tip" at
     the top of the second pole, one motor on the slider; no contacts (decorative floor at z = -3). -->
<mujoco model="inverted_double_pendulum">
  <compiler angle="degree" inertiafromgeom="true"/>
  <option timestep="0.01" integrator="RK4" gravity="1e-5 0 -9.81"/>
  <default>
    <joint damping=".05" armature="0"/>
    <geom contype="0" friction="1 .1 .1" rgba=".7 .7 0 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" pos="0 0 -3" size="40 40 40" rgba=".8 .9 .8 1"/>
    <geom name="rail" type="capsule" fromto="-1 0 0 1 0 0" size=".02" rgba=".3 .3 .7 1"/>
    <body name="cart" pos="0 0 0">
      <joint name="slider" type="slide" axis="1 0 0" pos="0 0 0" limited="true" range="-1 1" margin=".01"/>
      <geom name="cart" type="capsule" fromto="-.1 0 0 .1 0 0" size=".1"/>
      <body name="pole" pos="0 0 0">
        <joint name="hinge" type="hinge" axis="0 1 0" pos="0 0 0" limited="false"/>
        <geom name="cpole" type="capsule" fromto="0 0 0 0 0 .6" size=".045" rgba="0 .7 .7 1"/>
        <body name="pole2" pos="0 0 .6">
          <joint name="hinge2" type="hinge" axis="0 1 0" pos="0 0 0" limited="false"/>
          <geom name="cpole2" type="capsule" fromto="0 0 0 0 0 .6" size=".045" rgba="0 .7 .7 1"/>
          <site name="tip" pos="0 0 .6" size=".01"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="slide" joint="slider" gear="500"/>
  </actuator>
</mujoco>
