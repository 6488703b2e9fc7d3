<!--
  One human alone, Menagerie style: human.xml standing in mjcrowd's arena
  (../arena/arena.xml). The human does not touch the floor (collision masks,
  see human.xml): it glides on its two slide joints.
-->
<mujoco model="human scene">
  <include file="human.xml"/>
  <include file="../arena/arena.xml"/>

  <!-- The viewer's free camera frames the human, not the whole 24 m floor. -->
  <statistic center="0 0 0.85" extent="2"/>
  <visual>
    <global azimuth="140" elevation="-20"/>
  </visual>
</mujoco>
