<!-- Pusher (Gymnasium v4 semantics), written for curio from the facts in docs/tasks.md §11.
     A 7-dof PR2-like arm pushing a (nearly massless) cylinder towards a goal on a table plane.
     Contacts only between the table, the three gripper capsules and the object cylinder. -->
<mujoco model="pusher">
  <compiler angle="radian" inertiafromgeom="true"/>
  <option timestep="0.01" integrator="Euler" iterations="20" gravity="0 0 0"/>
  <default>
    <joint limited="true" armature=".04" damping="1"/>
    <geom friction=".8 .1 .1" density="300" margin=".002" condim="1" contype="0" conaffinity="0"/>
    <motor ctrllimited="true" ctrlrange="-2 2"/>
  </default>
  <worldbody>
    <geom name="table" type="plane" pos="0 .5 -.325" size="1 1 .1" contype="1" conaffinity="1"/>
    <!-- arm -->
    <body name="r_shoulder_pan_link" pos="0 -.6 0">
      <joint name="r_shoulder_pan_joint" type="hinge" axis="0 0 1" pos="0 0 0" range="-2.2854 1.714602" damping="1"/>
      <!-- decorative "eyes" (they count in the link's mass) -->
      <geom name="e1" type="sphere" pos="-.06 .05 .2" size=".05"/>
      <geom name="e2" type="sphere" pos=".06 .05 .2" size=".05"/>
      <geom name="e1p" type="sphere" pos="-.06 .09 .2" size=".03"/>
      <geom name="e2p" type="sphere" pos=".06 .09 .2" size=".03"/>
      <geom name="sp" type="capsule" fromto="0 0 -.4 0 0 .2" size=".1"/>
      <body name="r_shoulder_lift_link" pos=".1 0 0">
        <joint name="r_shoulder_lift_joint" type="hinge" axis="0 1 0" pos="0 0 0" range="-.5236 1.3963" damping="1"/>
        <geom name="sl" type="capsule" fromto="0 -.1 0 0 .1 0" size=".1"/>
        <body name="r_upper_arm_roll_link" pos="0 0 0">
          <joint name="r_upper_arm_roll_joint" type="hinge" axis="1 0 0" pos="0 0 0" range="-1.5 1.7" damping=".1"/>
          <geom name="uar" type="capsule" fromto="-.1 0 0 .1 0 0" size=".02"/>
          <body name="r_upper_arm_link" pos="0 0 0">
            <geom name="ua" type="capsule" fromto="0 0 0 .4 0 0" size=".06"/>
            <body name="r_elbow_flex_link" pos=".4 0 0">
              <joint name="r_elbow_flex_joint" type="hinge" axis="0 1 0" pos="0 0 0" range="-2.3213 0" damping=".1"/>
              <geom name="ef" type="capsule" fromto="0 -.02 0 0 .02 0" size=".06"/>
              <body name="r_forearm_roll_link" pos="0 0 0">
                <joint name="r_forearm_roll_joint" type="hinge" axis="1 0 0" pos="0 0 0" range="-1.5 1.5" damping=".1"/>
                <geom name="fr" type="capsule" fromto="-.1 0 0 .1 0 0" size=".02"/>
                <body name="r_forearm_link" pos="0 0 0">
                  <geom name="fa" type="capsule" fromto="0 0 0 .291 0 0" size=".05"/>
                  <body name="r_wrist_flex_link" pos=".321 0 0">
                    <joint name="r_wrist_flex_joint" type="hinge" axis="0 1 0" pos="0 0 0" range="-1.094 0" damping=".1"/>
                    <geom name="wf" type="capsule" fromto="0 -.02 0 0 .02 0" size=".01"/>
                    <body name="r_wrist_roll_link" pos="0 0 0">
                      <joint name="r_wrist_roll_joint" type="hinge" axis="1 0 0" pos="0 0 0" range="-1.5 1.5" damping=".1"/>
                      <body name="tips_arm" pos="0 0 0">
                        <geom name="tip_arml" type="sphere" pos=".1 -.1 0" size=".01"/>
                        <geom name="tip_armr" type="sphere" pos=".1 .1 0" size=".01"/>
                      </body>
                      <!-- gripper: a bar along y and two prongs along x (the only arm geoms that collide) -->
                      <geom name="grip_bar" type="capsule" fromto="0 -.1 0 0 .1 0" size=".02" contype="1" conaffinity="1"/>
                      <geom name="grip_l" type="capsule" fromto="0 -.1 0 .1 -.1 0" size=".02" contype="1" conaffinity="1"/>
                      <geom name="grip_r" type="capsule" fromto="0 .1 0 .1 .1 0" size=".02" contype="1" conaffinity="1"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    <!-- object: first slide along y, then along x -->
    <body name="object" pos=".45 -.05 -.275">
      <joint name="obj_slidey" type="slide" axis="0 1 0" pos="0 0 0" range="-10.3213 10.3" damping=".5"/>
      <joint name="obj_slidex" type="slide" axis="1 0 0" pos="0 0 0" range="-10.3213 10.3" damping=".5"/>
      <geom name="object_ball" type="sphere" size=".05" density="1e-5" rgba="1 1 1 0"/>
      <geom name="object" type="cylinder" size=".05 .05" density="1e-5" contype="1" conaffinity="0" rgba="1 1 1 1"/>
    </body>
    <!-- goal marker: never touched -->
    <body name="goal" pos=".45 -.05 -.323">
      <joint name="goal_slidey" type="slide" axis="0 1 0" pos="0 0 0" range="-10.3213 10.3" damping=".5"/>
      <joint name="goal_slidex" type="slide" axis="1 0 0" pos="0 0 0" range="-10.3213 10.3" damping=".5"/>
      <geom name="goal" type="cylinder" size=".08 .001" density="1e-5" rgba="1 0 0 1"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="r_shoulder_pan" joint="r_shoulder_pan_joint" gear="1"/>
    <motor name="r_shoulder_lift" joint="r_shoulder_lift_joint" gear="1"/>
    <motor name="r_upper_arm_roll" joint="r_upper_arm_roll_joint" gear="1"/>
    <motor name="r_elbow_flex" joint="r_elbow_flex_joint" gear="1"/>
    <motor name="r_forearm_roll" joint="r_forearm_roll_joint" gear="1"/>
    <motor name="r_wrist_flex" joint="r_wrist_flex_joint" gear="1"/>
    <motor name="r_wrist_roll" joint="r_wrist_roll_joint" gear="1"/>
  </actuator>
</mujoco>
