<robot name="x">
  <link name="a"/>
  <link name="b"/>
  <joint name="j1" type="revolute">
    <parent link="zz"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/>
  </joint>
</robot>
