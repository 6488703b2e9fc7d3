<!--
  Human body template for mjcrowd: a 70 kg upright cylinder, radius 0.3 m
  (CrowdNav's human radius), 1.7 m tall, moving in the plane on two slide
  joints. Two velocity servos track a commanded planar velocity:
  time constant m / kv = 70 / 700 = 0.1 s, force limit 300 N per axis, so a
  human reaches a new ORCA velocity within a 0.25 s step, yet contacts can stop
  or slow it and it pushes back with bounded force.

  Collision masks (contype / conaffinity = 2 / 4): a human collides with the
  robot chassis (4 / 2) and wheels (1 / 3), not with the floor (1 / 1) and not
  with other humans. Human-human avoidance is ORCA's job, as in CrowdNav, where
  human-human overlaps are only counted; contacts between humans would fight
  the ORCA velocities and jam dense crowds.

  Compose one copy per human, e.g. with MjSpec:
    frame = scene.worldbody.add_frame(pos=[x, y, 0])
    frame.attach_body(human_spec.body("human"), "human_3/", "")
  The slide joints then read the position relative to that frame.
-->
<mujoco model="human">
  <compiler angle="radian" autolimits="true"/>

  <option integrator="implicitfast" timestep="0.002"/>

  <default>
    <default class="human">
      <!-- No damping: the servo alone sets the speed; there is no floor contact. -->
      <joint type="slide" damping="0"/>
      <velocity kv="700" forcerange="-300 300" ctrlrange="-2 2"/>
      <default class="human_collision">
        <geom type="cylinder" contype="2" conaffinity="4" condim="3" friction="0.5 0.005 0.0001"
          group="3"/>
      </default>
      <default class="human_visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="clothes" rgba="0.75 0.3 0.25 1"/>
    <material name="skin" rgba="0.85 0.68 0.55 1"/>
  </asset>

  <worldbody>
    <!-- Body origin at mid height: the cylinder spans z = 0 .. 1.7 m. -->
    <body name="human" pos="0 0 0.85" childclass="human">
      <joint name="slide_x" axis="1 0 0"/>
      <joint name="slide_y" axis="0 1 0"/>
      <geom name="body_collision" class="human_collision" size="0.3 0.85" mass="70"/>
      <geom name="torso_visual" class="human_visual" type="cylinder" size="0.29 0.72" pos="0 0 -0.12"
        material="clothes"/>
      <geom name="head_visual" class="human_visual" type="sphere" size="0.12" pos="0 0 0.72"
        material="skin"/>
      <site name="human" pos="0 0 -0.85" size="0.02" group="5"/>
    </body>
  </worldbody>

  <actuator>
    <velocity name="velocity_x" class="human" joint="slide_x"/>
    <velocity name="velocity_y" class="human" joint="slide_y"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="0 0"/>
  </keyframe>
</mujoco>
