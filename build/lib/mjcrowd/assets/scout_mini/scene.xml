<!--
  The robot alone, Menagerie style: scout_mini.xml standing in mjcrowd's arena
  (../arena/arena.xml: floor, light, skybox, top_down camera), the same arena
  the crowd scene of mjcrowd/worlds/scene.py is built on.
-->
<mujoco model="scout_mini scene">
  <include file="scout_mini.xml"/>
  <include file="../arena/arena.xml"/>

  <!-- The viewer's free camera frames the robot, not the whole 24 m floor. -->
  <statistic center="0 0 0.15" extent="1.2"/>
  <visual>
    <global azimuth="140" elevation="-25"/>
  </visual>
</mujoco>
