<?xml version="1.0"?>
<!-- Links with mesh collision geometry: an STL by a relative path, scaled; an OBJ through a
     package:// URL resolved beside the URDF's folders (test_data/meshes). -->
<robot name="mesh_arm">
  <link name="base"><collision><geometry><mesh filename="../../meshes/cube.stl" scale="0.2 0.2 0.05"/></geometry></collision></link>
  <link name="column"><collision><origin xyz="0 0 0.25"/><geometry><mesh filename="package://test_data/meshes/tray.obj" scale="0.01 0.01 0.01"/></geometry></collision></link>
  <joint name="turn" type="revolute"><parent link="base"/><child link="column"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>
