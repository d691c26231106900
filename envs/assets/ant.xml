<!-- Ant (Gymnasium v4 semantics), written for curio from the facts in docs/tasks.md §5.
     Quadruped: free-floating torso sphere; each leg = welded hip link, hip hinge (about z), ankle
     hinge; eight motors listed hip_4, ankle_4 first (actuator order differs from qpos order).
     Angles in degrees; masses from geom volume x density 5. -->
<mujoco model="ant">
  <compiler angle="degree" inertiafromgeom="true"/>
  <option timestep="0.01" integrator="RK4"/>
  <default>
    <joint limited="true" armature="1" damping="1"/>
    <geom contype="1" conaffinity="0" condim="3" friction="1 .5 .5" margin=".01" density="5"/>
    <motor ctrllimited="true" ctrlrange="-1 1" gear="150"/>
  </default>
  <worldbody>
    <!-- the only geom with conaffinity 1: robot-floor contacts only -->
    <geom name="floor" type="plane" pos="0 0 0" size="40 40 40" conaffinity="1" condim="3"/>
    <body name="torso" pos="0 0 .75">
      <geom name="torso_geom" type="sphere" pos="0 0 0" size=".25"/>
      <joint name="root" type="free" pos="0 0 0" limited="false" armature="0" damping="0" margin=".01"/>
      <!-- leg 1: front left (+x, +y) -->
      <body name="front_left_leg" pos="0 0 0">
        <geom name="hip_link_1_geom" type="capsule" fromto="0 0 0 .2 .2 0" size=".08"/>
        <body name="aux_1" pos=".2 .2 0">
          <joint name="hip_1" type="hinge" pos="0 0 0" axis="0 0 1" range="-30 30"/>
          <geom name="leg_1_geom" type="capsule" fromto="0 0 0 .2 .2 0" size=".08"/>
          <body pos=".2 .2 0">
            <joint name="ankle_1" type="hinge" pos="0 0 0" axis="-1 1 0" range="30 70"/>
            <geom name="ankle_1_geom" type="capsule" fromto="0 0 0 .4 .4 0" size=".08"/>
          </body>
        </body>
      </body>
      <!-- leg 2: front right (-x, +y) -->
      <body name="front_right_leg" pos="0 0 0">
        <geom name="hip_link_2_geom" type="capsule" fromto="0 0 0 -.2 .2 0" size=".08"/>
        <body name="aux_2" pos="-.2 .2 0">
          <joint name="hip_2" type="hinge" pos="0 0 0" axis="0 0 1" range="-30 30"/>
          <geom name="leg_2_geom" type="capsule" fromto="0 0 0 -.2 .2 0" size=".08"/>
          <body pos="-.2 .2 0">
            <joint name="ankle_2" type="hinge" pos="0 0 0" axis="1 1 0" range="-70 -30"/>
            <geom name="ankle_2_geom" type="capsule" fromto="0 0 0 -.4 .4 0" size=".08"/>
          </body>
        </body>
      </body>
      <!-- leg 3: back (-x, -y) -->
      <body name="back_leg" pos="0 0 0">
        <geom name="hip_link_3_geom" type="capsule" fromto="0 0 0 -.2 -.2 0" size=".08"/>
        <body name="aux_3" pos="-.2 -.2 0">
          <joint name="hip_3" type="hinge" pos="0 0 0" axis="0 0 1" range="-30 30"/>
          <geom name="leg_3_geom" type="capsule" fromto="0 0 0 -.2 -.2 0" size=".08"/>
          <body pos="-.2 -.2 0">
            <joint name="ankle_3" type="hinge" pos="0 0 0" axis="-1 1 0" range="-70 -30"/>
            <geom name="ankle_3_geom" type="capsule" fromto="0 0 0 -.4 -.4 0" size=".08"/>
          </body>
        </body>
      </body>
      <!-- leg 4: right back (+x, -y) -->
      <body name="right_back_leg" pos="0 0 0">
        <geom name="hip_link_4_geom" type="capsule" fromto="0 0 0 .2 -.2 0" size=".08"/>
        <body name="aux_4" pos=".2 -.2 0">
          <joint name="hip_4" type="hinge" pos="0 0 0" axis="0 0 1" range="-30 30"/>
          <geom name="leg_4_geom" type="capsule" fromto="0 0 0 .2 -.2 0" size=".08"/>
          <body pos=".2 -.2 0">
            <joint name="ankle_4" type="hinge" pos="0 0 0" axis="1 1 0" range="30 70"/>
            <geom name="ankle_4_geom" type="capsule" fromto="0 0 0 .4 -.4 0" size=".08"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="hip_4" joint="hip_4"/>
    <motor name="ankle_4" joint="ankle_4"/>
    <motor name="hip_1" joint="hip_1"/>
    <motor name="ankle_1" joint="ankle_1"/>
    <motor name="hip_2" joint="hip_2"/>
    <motor name="ankle_2" joint="ankle_2"/>
    <motor name="hip_3" joint="hip_3"/>
    <motor name="ankle_3" joint="ankle_3"/>
  </actuator>
</mujoco>
