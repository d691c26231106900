<!-- Walker2d (Gymnasium v4 semantics), written for curio from the facts in docs/tasks.md §4.
     Planar biped: root slides x/z and hinge y, two thigh/leg/foot chains (right, left), six motors.
     Local coordinates: the torso body sits at z 1.25 (rootz ref 1.25, so qpos[1] is the torso height);
     every child body sits at its hinge point. v4 frictions: right foot 0.9, left foot 1.9. -->
<mujoco model="walker2d">
  <compiler angle="degree" coordinate="local" inertiafromgeom="true"/>
  <option timestep="0.002" integrator="RK4"/>
  <default>
    <joint limited="true" armature="0.01" damping=".1"/>
    <geom contype="1" conaffinity="0" condim="3" friction=".7 .1 .1" density="1000"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" pos="0 0 0" size="40 40 40" conaffinity="1" condim="3"/>
    <body name="torso" pos="0 0 1.25">
      <joint name="rootx" type="slide" axis="1 0 0" pos="0 0 0" limited="false" armature="0" damping="0" stiffness="0"/>
      <joint name="rootz" type="slide" axis="0 0 1" pos="0 0 0" ref="1.25" limited="false" armature="0" damping="0" stiffness="0"/>
      <joint name="rooty" type="hinge" axis="0 1 0" pos="0 0 0" limited="false" armature="0" damping="0" stiffness="0"/>
      <geom name="torso_geom" type="capsule" fromto="0 0 .2 0 0 -.2" size=".05" friction=".9"/>
      <!-- right leg: thigh hinge at world z 1.05, leg hinge at 0.60, foot hinge at (0, 0, 0.10) -->
      <body name="thigh" pos="0 0 -.2">
        <joint name="thigh_joint" type="hinge" axis="0 -1 0" pos="0 0 0" range="-150 0"/>
        <geom name="thigh_geom" type="capsule" fromto="0 0 0 0 0 -.45" size=".05" friction=".9"/>
        <body name="leg" pos="0 0 -.45">
          <joint name="leg_joint" type="hinge" axis="0 -1 0" pos="0 0 0" range="-150 0"/>
          <geom name="leg_geom" type="capsule" fromto="0 0 0 0 0 -.5" size=".04" friction=".9"/>
          <body name="foot" pos="0 0 -.5">
            <joint name="foot_joint" type="hinge" axis="0 -1 0" pos="0 0 0" range="-45 45"/>
            <geom name="foot_geom" type="capsule" fromto="0 0 0 .2 0 0" size=".06" friction=".9"/>
          </body>
        </body>
      </body>
      <!-- left leg: same geometry, left foot friction 1.9 -->
      <body name="thigh_left" pos="0 0 -.2">
        <joint name="thigh_left_joint" type="hinge" axis="0 -1 0" pos="0 0 0" range="-150 0"/>
        <geom name="thigh_left_geom" type="capsule" fromto="0 0 0 0 0 -.45" size=".05" friction=".9"/>
        <body name="leg_left" pos="0 0 -.45">
          <joint name="leg_left_joint" type="hinge" axis="0 -1 0" pos="0 0 0" range="-150 0"/>
          <geom name="leg_left_geom" type="capsule" fromto="0 0 0 0 0 -.5" size=".04" friction=".9"/>
          <body name="foot_left" pos="0 0 -.5">
            <joint name="foot_left_joint" type="hinge" axis="0 -1 0" pos="0 0 0" range="-45 45"/>
            <geom name="foot_left_geom" type="capsule" fromto="0 0 0 .2 0 0" size=".06" friction="1.9"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="thigh_joint" joint="thigh_joint" gear="100"/>
    <motor name="leg_joint" joint="leg_joint" gear="100"/>
    <motor name="foot_joint" joint="foot_joint" gear="100"/>
    <motor name="thigh_left_joint" joint="thigh_left_joint" gear="100"/>
    <motor name="leg_left_joint" joint="leg_left_joint" gear="100"/>
    <motor name="foot_left_joint" joint="foot_left_joint" gear="100"/>
  </actuator>
</mujoco>
