<robot name="two_link" version="1.2">
  <!-- A planar two-link arm with a box link, a mesh link (convex hull) and a TCP. -->
  <link name="base"/>
  <link name="upper"><collision><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.05 0.05"/></geometry></collision></link>
  <link name="lower"><collision><geometry><mesh filename="tetra.obj" scale="0.4 0.1 0.1"/></geometry></collision></link>
  <link name="tool_tcp"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" velocity="2" effort="1"/>
  </joint>
  <joint name="elbow" type="revolute">
    <origin xyz="0.5 0 0"/>
    <parent link="upper"/><child link="lower"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" velocity="2" effort="1" acceleration="4"/>
  </joint>
  <joint name="tool" type="fixed">
    <origin xyz="0.4 0 0"/>
    <parent link="lower"/><child link="tool_tcp"/>
  </joint>
</robot>
