<!--
  The robot alone, Menagerie style: kobuki.xml standing in mjcrowd's arena
  (../arena/arena.xml: floor, light, skybox, top_down camera), the same arena
  the crowd scene of mjcrowd/worlds/scene.py is built on.
-->
<mujoco model="kobuki scene">
  <include file="kobuki.xml"/>
  <include file="../arena/arena.xml"/>

  <!-- The viewer's free camera frames the robot, not the whole 24 m floor. -->
  <statistic center="0 0 0.08" extent="0.8"/>
  <visual>
    <global azimuth="140" elevation="-25"/>
  </visual>
</mujoco>
