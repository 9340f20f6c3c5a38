<robot name="x">
  <link name="a"/>
  <link name="b"/>
  <joint name="fixed" type="fixed"><parent link="a"/><child link="b"/></joint>
</robot>
