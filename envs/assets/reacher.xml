<!-- Reacher (Gymnasium v4 semantics), written for curio from the facts in docs/tasks.md §9.
     A planar two-link arm (hinges about z) reaching for a target moved by two slide joints;
     the arena walls are visual only (every geom has contype 0: no contacts). -->
<mujoco model="reacher">
  <compiler angle="radian" inertiafromgeom="true"/>
  <option timestep="0.01" integrator="RK4" gravity="0 0 -9.81"/>
  <default>
    <joint limited="true" armature="1" damping="1"/>
    <geom contype="0" friction="1 .1 .1" rgba=".7 .7 0 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
  </default>
  <worldbody>
    <!-- arena (visual) -->
    <geom name="ground" type="plane" pos="0 0 0" size="1 1 10" conaffinity="0" rgba=".9 .9 .9 1"/>
    <geom name="side_s" type="capsule" fromto="-.3 -.3 .01 .3 -.3 .01" size=".02" conaffinity="0"/>
    <geom name="side_e" type="capsule" fromto=".3 -.3 .01 .3 .3 .01" size=".02" conaffinity="0"/>
    <geom name="side_n" type="capsule" fromto="-.3 .3 .01 .3 .3 .01" size=".02" conaffinity="0"/>
    <geom name="side_w" type="capsule" fromto="-.3 -.3 .01 -.3 .3 .01" size=".02" conaffinity="0"/>
    <geom name="root" type="cylinder" fromto="0 0 0 0 0 .02" size=".011" conaffinity="0"/>
    <!-- arm -->
    <body name="body0" pos="0 0 .01">
      <joint name="joint0" type="hinge" axis="0 0 1" pos="0 0 0" limited="false"/>
      <geom name="link0" type="capsule" fromto="0 0 0 .1 0 0" size=".01"/>
      <body name="body1" pos=".1 0 0">
        <joint name="joint1" type="hinge" axis="0 0 1" pos="0 0 0" range="-3 3"/>
        <geom name="link1" type="capsule" fromto="0 0 0 .1 0 0" size=".01"/>
        <body name="fingertip" pos=".11 0 0">
          <geom name="fingertip" type="sphere" pos="0 0 0" size=".01"/>
        </body>
      </body>
    </body>
    <!-- target: its world xy equals (target_x, target_y) because the refs equal the body offset -->
    <body name="target" pos=".1 -.1 .01">
      <joint name="target_x" type="slide" axis="1 0 0" pos="0 0 0" range="-.27 .27" ref=".1" armature="0" damping="0"/>
      <joint name="target_y" type="slide" axis="0 1 0" pos="0 0 0" range="-.27 .27" ref="-.1" armature="0" damping="0"/>
      <geom name="target" type="sphere" pos="0 0 0" size=".009" conaffinity="0"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="joint0" joint="joint0" gear="200"/>
    <motor name="joint1" joint="joint1" gear="200"/>
  </actuator>
</mujoco>
