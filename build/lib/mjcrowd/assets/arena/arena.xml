<!--
  The arena every mjcrowd scene stands in: a 24 x 24 m floor (drawn; as a
  plane it collides everywhere), a light overhead, a skybox and the top_down
  camera. mjcrowd/worlds/scene.py attaches the robot and the humans to it;
  the scene.xml files of assets/scout_mini and assets/human include it.

  top_down looks straight down at the arena centre from 10 m (above the 1.7 m
  humans). It is orthographic with a 12 m view height, so the image covers
  +-6 m (more across, with a wide aspect) without perspective distortion of the
  humans.

  No <statistic>: it frames the viewer's free camera (and scales the clipping
  planes), which each scene sets for what it shows: the crowd scene the whole
  arena, scout_mini/scene.xml the robot.
-->
<mujoco model="arena">
  <compiler angle="radian"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <!-- The largest off-screen frame a renderer may ask for (mjcrowd.viz raises it when needed). -->
    <global offwidth="1280" offheight="960"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512"
      height="3072"/>
    <texture name="groundplane" type="2d" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
      rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <!-- texuniform: texrepeat counts repeats per metre. -->
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="1 1" reflectance="0.2"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 8" dir="0 0 -1" directional="true"/>
    <!-- Friction 0.5; MuJoCo uses the larger of the two geoms' values, so wheel
         contacts see the wheels' 0.8. contype/conaffinity 1/1: only the wheels
         touch it, humans and the chassis do not. size[2] is the grid MuJoCo
         draws the plane with (no physics): under a directional light 1 m
         cells look the same as 0.05 m ones and render 2x faster in llvmpipe. -->
    <geom name="floor" type="plane" size="12 12 1" material="groundplane" friction="0.5 0.005 0.0001"
      contype="1" conaffinity="1"/>
    <camera name="top_down" pos="0 0 10" xyaxes="1 0 0 0 1 0" projection="orthographic" fovy="12"/>
  </worldbody>
</mujoco>
