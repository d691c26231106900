<!-- Hopper (Gymnasium v4 semantics), written for curio from the facts in docs/tasks.md §3.
     Planar one-legged hopper: root slides x/z and hinge y, thigh/leg/foot hinges, three motors.
     Local coordinates: the torso body sits at z 1.25 (rootz ref 1.25, so qpos[1] is the torso height);
     every child body sits at its hinge point. -->
<mujoco model="hopper">
  <compiler angle="degree" coordinate="local" inertiafromgeom="true"/>
  <option timestep="0.002" integrator="RK4"/>
  <default>
    <joint limited="true" armature="1" damping="1"/>
    <geom contype="1" conaffinity="1" condim="1" margin="0.001" solimp=".8 .8 .01" solref=".02 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
  </default>
  <worldbody>
    <!-- floor friction is MuJoCo's default (1, 0.005, 0.0001); contacts take the element-wise max -->
    <geom name="floor" type="plane" pos="0 0 0" size="20 20 .125" conaffinity="1" condim="3"/>
    <body name="torso" pos="0 0 1.25">
      <joint name="rootx" type="slide" axis="1 0 0" pos="0 0 0" limited="false" armature="0" damping="0" stiffness="0"/>
      <joint name="rootz" type="slide" axis="0 0 1" pos="0 0 0" ref="1.25" limited="false" armature="0" damping="0" stiffness="0"/>
      <joint name="rooty" type="hinge" axis="0 1 0" pos="0 0 0" limited="false" armature="0" damping="0" stiffness="0"/>
      <geom name="torso_geom" type="capsule" fromto="0 0 .2 0 0 -.2" size=".05" friction=".9"/>
      <!-- thigh hinge at world z 1.05 -->
      <body name="thigh" pos="0 0 -.2">
        <joint name="thigh_joint" type="hinge" axis="0 -1 0" pos="0 0 0" range="-150 0"/>
        <geom name="thigh_geom" type="capsule" fromto="0 0 0 0 0 -.45" size=".05" friction=".9"/>
        <!-- leg hinge at world z 0.60 -->
        <body name="leg" pos="0 0 -.45">
          <joint name="leg_joint" type="hinge" axis="0 -1 0" pos="0 0 0" range="-150 0"/>
          <geom name="leg_geom" type="capsule" fromto="0 0 0 0 0 -.5" size=".04" friction=".9"/>
          <!-- foot hinge at world (0, 0, 0.10); the foot runs from x -0.13 to x 0.26 -->
          <body name="foot" pos="0 0 -.5">
            <joint name="foot_joint" type="hinge" axis="0 -1 0" pos="0 0 0" range="-45 45"/>
            <geom name="foot_geom" type="capsule" fromto="-.13 0 0 .26 0 0" size=".06" friction="2"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="thigh_joint" joint="thigh_joint" gear="200"/>
    <motor name="leg_joint" joint="leg_joint" gear="200"/>
    <motor name="foot_joint" joint="foot_joint" gear="200"/>
  </actuator>
</mujoco>
