<!-- Swimmer (Gymnasium v4 semantics), written for curio from the facts in docs/tasks.md §10.
     Three-link swimmer in a viscous medium (inertia-box fluid model: density 4000, viscosity 0.1),
     root slides x/y and hinge z, two motorised hinges. No contacts: every geom has contype =
     conaffinity = 0. -->
<mujoco model="swimmer">
  <compiler angle="degree" coordinate="local" inertiafromgeom="true"/>
  <option timestep="0.01" integrator="RK4" density="4000" viscosity="0.1"/>
  <default>
    <joint armature="0.1"/>
    <geom contype="0" conaffinity="0" condim="1"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" pos="0 0 -.1" size="40 40 .1"/>
    <body name="torso" pos="0 0 0">
      <joint name="slider1" type="slide" axis="1 0 0" pos="0 0 0"/>
      <joint name="slider2" type="slide" axis="0 1 0" pos="0 0 0"/>
      <joint name="free_body_rot" type="hinge" axis="0 0 1" pos="0 0 0"/>
      <geom name="torso_geom" type="capsule" fromto="1.5 0 0 .5 0 0" size=".1" density="1000"/>
      <body name="mid" pos=".5 0 0">
        <joint name="motor1_rot" type="hinge" axis="0 0 1" pos="0 0 0" limited="true" range="-100 100"/>
        <geom name="mid_geom" type="capsule" fromto="0 0 0 -1 0 0" size=".1" density="1000"/>
        <body name="back" pos="-1 0 0">
          <joint name="motor2_rot" type="hinge" axis="0 0 1" pos="0 0 0" limited="true" range="-100 100"/>
          <geom name="back_geom" type="capsule" fromto="0 0 0 -1 0 0" size=".1" density="1000"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="motor1_rot" joint="motor1_rot" gear="150"/>
    <motor name="motor2_rot" joint="motor2_rot" gear="150"/>
  </actuator>
</mujoco>
