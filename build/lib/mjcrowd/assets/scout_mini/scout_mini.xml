<!--
  SCOUT-MINI-like 4-wheel skid-steer base (AgileX SCOUT MINI proportions).
  Frame: x forward, y left, z up; the root body origin sits on the wheel axles,
  0.08 m above the ground. See README.md for sources and derivations.
-->
<mujoco model="scout_mini">
  <compiler angle="radian" autolimits="true"/>

  <!-- implicitfast: the velocity servos (kv) and joint damping are integrated
       implicitly. 0.002 s: at 0.005 s skid-steer turning is under-predicted. -->
  <option integrator="implicitfast" timestep="0.002"/>

  <default>
    <default class="scout_mini">
      <default class="visual">
        <geom type="box" contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="collision">
        <!-- Chassis: collides with humans (contype 2), not with the floor or wheels. -->
        <geom type="box" contype="4" conaffinity="2" group="3" condim="3"/>
      </default>
      <default class="wheel">
        <!-- armature: without it the bare 0.0048 kg m^2 wheel spin mode is so
             light (J / kv < timestep) that it chatters against floor friction
             and the turn rate depends on the timestep; see README.md. -->
        <joint type="hinge" axis="0 1 0" damping="0.05" armature="0.02"/>
        <!-- One velocity servo per hub motor; limits justified in README.md. -->
        <velocity kv="10" forcerange="-8 8" ctrlrange="-37.5 37.5"/>
        <default class="wheel_visual">
          <geom type="cylinder" size="0.08 0.045" zaxis="0 1 0" contype="0" conaffinity="0"
            group="2" density="0" material="tyre"/>
        </default>
        <default class="wheel_collision">
          <!-- A sphere gives one smooth contact point with the floor and no edge
               chatter while the wheels skid sideways. Collides with the floor
               (contype 1) and with humans (contype 2). -->
          <geom type="sphere" size="0.08" contype="1" conaffinity="3" group="3" condim="3"
            friction="0.8 0.005 0.0001" density="0"/>
        </default>
      </default>
    </default>
  </default>

  <asset>
    <material name="body_dark" rgba="0.15 0.15 0.17 1"/>
    <material name="body_top" rgba="0.35 0.36 0.38 1"/>
    <material name="bumper" rgba="0.05 0.05 0.05 1"/>
    <material name="accent" rgba="0.9 0.55 0.1 1"/>
    <material name="tyre" rgba="0.08 0.08 0.08 1"/>
    <material name="hub" rgba="0.6 0.6 0.62 1"/>
  </asset>

  <worldbody>
    <body name="base_link" pos="0 0 0.08" childclass="scout_mini">
      <freejoint name="root"/>
      <!-- Chassis 0.58 x 0.38 x 0.138 m, 17 kg (23 kg total minus four 1.5 kg
           wheels); MuJoCo computes its inertia from this box. Bottom at 0.107 m
           above ground, top at 0.245 m (overall height). -->
      <geom name="chassis_collision" class="collision" size="0.29 0.19 0.069" pos="0 0 0.096"
        mass="17"/>
      <geom name="chassis_visual" class="visual" size="0.29 0.19 0.062" pos="0 0 0.089"
        material="body_dark"/>
      <geom name="top_plate_visual" class="visual" size="0.27 0.18 0.007" pos="0 0 0.158"
        material="body_top"/>
      <geom name="front_bumper_visual" class="visual" size="0.015 0.17 0.03" pos="0.29 0 0.07"
        material="bumper"/>
      <geom name="rear_bumper_visual" class="visual" size="0.015 0.17 0.03" pos="-0.29 0 0.07"
        material="bumper"/>
      <geom name="front_light_visual" class="visual" size="0.004 0.12 0.012" pos="0.306 0 0.07"
        material="accent"/>
      <site name="chassis" pos="0 0 0" size="0.02" group="5"/>
      <!-- Follows the robot, 2 m behind and 1.2 m up, looking at the base. -->
      <camera name="chase" pos="-2 0 1.2" xyaxes="0 -1 0 0.5 0 0.866"/>

      <!-- Wheels: wheelbase 0.451 m (x = +-0.2255), track 0.49 m (y = +-0.245).
           Inertia of a solid 1.5 kg cylinder, r 0.08 m, width 0.09 m:
           axle m r^2 / 2 = 0.0048, diameter m (3 r^2 + w^2) / 12 = 0.003413. -->
      <body name="front_left_wheel" pos="0.2255 0.245 0">
        <inertial pos="0 0 0" mass="1.5" diaginertia="0.003413 0.0048 0.003413"/>
        <joint name="front_left_wheel" class="wheel"/>
        <geom name="front_left_wheel_collision" class="wheel_collision"/>
        <geom name="front_left_wheel_visual" class="wheel_visual"/>
        <geom name="front_left_hub_visual" class="wheel_visual" size="0.035 0.046" material="hub"/>
      </body>
      <body name="front_right_wheel" pos="0.2255 -0.245 0">
        <inertial pos="0 0 0" mass="1.5" diaginertia="0.003413 0.0048 0.003413"/>
        <joint name="front_right_wheel" class="wheel"/>
        <geom name="front_right_wheel_collision" class="wheel_collision"/>
        <geom name="front_right_wheel_visual" class="wheel_visual"/>
        <geom name="front_right_hub_visual" class="wheel_visual" size="0.035 0.046" material="hub"/>
      </body>
      <body name="rear_left_wheel" pos="-0.2255 0.245 0">
        <inertial pos="0 0 0" mass="1.5" diaginertia="0.003413 0.0048 0.003413"/>
        <joint name="rear_left_wheel" class="wheel"/>
        <geom name="rear_left_wheel_collision" class="wheel_collision"/>
        <geom name="rear_left_wheel_visual" class="wheel_visual"/>
        <geom name="rear_left_hub_visual" class="wheel_visual" size="0.035 0.046" material="hub"/>
      </body>
      <body name="rear_right_wheel" pos="-0.2255 -0.245 0">
        <inertial pos="0 0 0" mass="1.5" diaginertia="0.003413 0.0048 0.003413"/>
        <joint name="rear_right_wheel" class="wheel"/>
        <geom name="rear_right_wheel_collision" class="wheel_collision"/>
        <geom name="rear_right_wheel_visual" class="wheel_visual"/>
        <geom name="rear_right_hub_visual" class="wheel_visual" size="0.035 0.046" material="hub"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <velocity name="front_left_wheel" class="wheel" joint="front_left_wheel"/>
    <velocity name="front_right_wheel" class="wheel" joint="front_right_wheel"/>
    <velocity name="rear_left_wheel" class="wheel" joint="rear_left_wheel"/>
    <velocity name="rear_right_wheel" class="wheel" joint="rear_right_wheel"/>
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
    <!-- Resting on the floor of scene.xml: axles at wheel radius. -->
    <key name="home" qpos="0 0 0.08 1 0 0 0 0 0 0 0"/>
  </keyframe>
</mujoco>
