<mujoco model="scout_mini scene">
  <include file="scout_mini.xml"/>

  <statistic center="0 0 0.15" extent="1.2"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <global azimuth="140" elevation="-25" offwidth="1280" offheight="960"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512"
      height="3072"/>
    <texture name="groundplane" type="2d" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
      rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5" reflectance="0.2"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 3" dir="0 0 -1" directional="true"/>
    <!-- Floor friction 0.5; MuJoCo uses the larger of the two geoms' values,
         so wheel contacts see the wheels' 0.8. contype/conaffinity 1/1: only
         wheels touch it, humans and the chassis do not. -->
    <geom name="floor" size="0 0 0.05" type="plane" material="groundplane" friction="0.5"
      contype="1" conaffinity="1"/>
    <camera name="top_down" pos="0 0 6" xyaxes="1 0 0 0 1 0"/>
  </worldbody>
</mujoco>
