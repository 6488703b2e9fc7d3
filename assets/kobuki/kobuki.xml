<!--
  Kobuki-like differential-drive base (Yujin Robot Kobuki proportions, the
  TurtleBot 2's base): a round body on two driven wheels with a front and a
  rear caster. Frame: x forward, y left, z up; the root body origin sits on
  the wheel axle, 0.035 m above the ground. See README.md for sources,
  assumptions and derivations.
-->
<mujoco model="kobuki">
  <compiler angle="radian" autolimits="true"/>

  <!-- The same integrator and timestep as the SCOUT MINI and the crowd scene. -->
  <option integrator="implicitfast" timestep="0.002"/>

  <default>
    <default class="kobuki">
      <default class="visual">
        <geom type="cylinder" contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="collision">
        <!-- Body: collides with humans (contype 2), not with the floor or wheels. -->
        <geom type="cylinder" contype="4" conaffinity="2" group="3" condim="3"/>
      </default>
      <default class="caster_collision">
        <!-- Casters: floor only. priority 1 makes the caster's own friction the
             contact's (MuJoCo otherwise takes the larger of the pair, the
             floor's 0.5): a low-friction sphere stands in for a swivel
             caster that rolls and turns freely. -->
        <geom type="sphere" size="0.017" contype="1" conaffinity="1" group="3" condim="3"
          priority="1" friction="0.01 0.005 0.0001" density="0"/>
      </default>
      <default class="wheel">
        <!-- armature: the gear motor's rotor reflected through the gearbox
             (assumed, README.md); it also keeps the wheel's spin mode slower
             than the timestep. -->
        <joint type="hinge" axis="0 1 0" damping="0.005" armature="0.0025"/>
        <!-- One velocity servo per wheel motor; limits justified in README.md. -->
        <velocity kv="1" forcerange="-1 1" ctrlrange="-20 20"/>
        <default class="wheel_visual">
          <geom type="cylinder" size="0.035 0.0105" zaxis="0 1 0" contype="0" conaffinity="0"
            group="2" density="0" material="tyre"/>
        </default>
        <default class="wheel_collision">
          <!-- A sphere, as the SCOUT MINI's wheels: one smooth contact point.
               Collides with the floor (contype 1) and with humans (contype 2). -->
          <geom type="sphere" size="0.035" contype="1" conaffinity="3" group="3" condim="3"
            friction="0.8 0.005 0.0001" density="0"/>
        </default>
      </default>
    </default>
  </default>

  <asset>
    <material name="body_dark" rgba="0.12 0.12 0.14 1"/>
    <material name="body_top" rgba="0.3 0.31 0.33 1"/>
    <material name="accent" rgba="0.1 0.55 0.9 1"/>
    <material name="tyre" rgba="0.08 0.08 0.08 1"/>
    <material name="caster" rgba="0.6 0.6 0.62 1"/>
  </asset>

  <worldbody>
    <body name="base_link" pos="0 0 0.035" childclass="kobuki">
      <freejoint name="root"/>
      <!-- Body: a cylinder of the base's 351.5 mm diameter from 15 mm above
           the ground (clearance) to 124.8 mm (height), 2.05 kg (2.35 kg minus
           two 0.15 kg wheels); MuJoCo computes its inertia from it. -->
      <geom name="body_collision" class="collision" size="0.17575 0.0549" pos="0 0 0.0349" mass="2.05"/>
      <geom name="body_visual" class="visual" size="0.17575 0.052" pos="0 0 0.032" material="body_dark"/>
      <geom name="top_plate_visual" class="visual" size="0.17 0.003" pos="0 0 0.0868" material="body_top"/>
      <geom name="front_light_visual" class="visual" type="box" size="0.012 0.06 0.008" pos="0.165 0 0.06"
        material="accent"/>
      <site name="chassis" pos="0 0 0" size="0.02" group="5"/>
      <!-- Casters 0.115 m ahead of and behind the axle, 0.5 mm clear of the
           floor: the wheels carry the base (as the Kobuki's sprung wheels
           do) and a caster takes load only when the base pitches. Flush
           casters would take all of it and leave the wheels no traction. -->
      <geom name="front_caster_collision" class="caster_collision" pos="0.115 0 -0.0175"/>
      <geom name="rear_caster_collision" class="caster_collision" pos="-0.115 0 -0.0175"/>
      <geom name="front_caster_visual" class="visual" type="sphere" size="0.017" pos="0.115 0 -0.0175"
        material="caster"/>
      <geom name="rear_caster_visual" class="visual" type="sphere" size="0.017" pos="-0.115 0 -0.0175"
        material="caster"/>
      <!-- Follows the robot, as the SCOUT MINI's: 2 m behind and 1.2 m up. -->
      <camera name="chase" pos="-2 0 1.2" xyaxes="0 -1 0 0.5 0 0.866"/>

      <!-- Wheels 0.23 m apart (y = +-0.115). Inertia of a solid 0.15 kg
           cylinder, r 0.035 m, width 0.021 m: axle m r^2 / 2 = 9.1875e-5,
           diameter m (3 r^2 + w^2) / 12 = 5.145e-5. -->
      <body name="left_wheel" pos="0 0.115 0">
        <inertial pos="0 0 0" mass="0.15" diaginertia="5.145e-5 9.1875e-5 5.145e-5"/>
        <joint name="left_wheel" class="wheel"/>
        <geom name="left_wheel_collision" class="wheel_collision"/>
        <geom name="left_wheel_visual" class="wheel_visual"/>
      </body>
      <body name="right_wheel" pos="0 -0.115 0">
        <inertial pos="0 0 0" mass="0.15" diaginertia="5.145e-5 9.1875e-5 5.145e-5"/>
        <joint name="right_wheel" class="wheel"/>
        <geom name="right_wheel_collision" class="wheel_collision"/>
        <geom name="right_wheel_visual" class="wheel_visual"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <velocity name="left_wheel" class="wheel" joint="left_wheel"/>
    <velocity name="right_wheel" class="wheel" joint="right_wheel"/>
  </actuator>

  <sensor>
    <!-- Body-frame readout for the tracking layer: v = chassis_linvel[0],
         omega = chassis_angvel[2]. -->
    <framepos name="chassis_pos" objtype="site" objname="chassis"/>
    <framequat name="chassis_quat" objtype="site" objname="chassis"/>
    <velocimeter name="chassis_linvel" site="chassis"/>
    <gyro name="chassis_angvel" site="chassis"/>
  </sensor>

  <keyframe>
    <!-- Resting on the floor of scene.xml: axle at wheel radius. -->
    <key name="home" qpos="0 0 0.035 1 0 0 0 0 0"/>
  </keyframe>
</mujoco>
