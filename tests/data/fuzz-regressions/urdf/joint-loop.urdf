<?xml version="1.0"?>
<!-- Found by fuzz_urdf (a 4.8 kB mutation of the built-in ur5, reduced by hand): the joint "wrist"
     has its child link as its parent. urdfdom accepted it, and the walk from the tool link to
     the root never ended. -->
<robot name="loop">
  <link name="base"/>
  <link name="arm"/>
  <link name="tool"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="arm"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/>
  </joint>
  <joint name="wrist" type="revolute">
    <parent link="tool"/><child link="tool"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/>
  </joint>
</robot>
