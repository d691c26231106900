<!-- InvertedPendulum (Gymnasium v4 semantics), written for curio from the facts in docs/tasks.md §7.
     A cart on a rail (slide x) carrying one pole (hinge y); one motor on the slider; no contacts. -->
<mujoco model="inverted_pendulum">
  <compiler angle="degree" inertiafromgeom="true"/>
  <option timestep="0.02" integrator="RK4" gravity="0 0 -9.81"/>
  <default>
    <joint limited="true" armature="0" damping="1"/>
    <geom contype="0" friction="1 .1 .1" rgba=".7 .7 0 1"/>
    <motor ctrllimited="true" ctrlrange="-3 3"/>
  </default>
  <worldbody>
    <!-- visual rail along x -->
    <geom name="rail" type="capsule" fromto="-1 0 0 1 0 0" size=".02" rgba=".3 .3 .7 1"/>
    <body name="cart" pos="0 0 0">
      <joint name="slider" type="slide" axis="1 0 0" pos="0 0 0" range="-1 1"/>
      <geom name="cart" type="capsule" fromto="-.1 0 0 .1 0 0" size=".1"/>
      <body name="pole" pos="0 0 0">
        <joint name="hinge" type="hinge" axis="0 1 0" pos="0 0 0" range="-90 90"/>
        <geom name="cpole" type="capsule" fromto="0 0 0 .001 0 .6" size=".049" rgba="0 .7 .7 1"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="slide" joint="slider" gear="100"/>
  </actuator>
</mujoco>
