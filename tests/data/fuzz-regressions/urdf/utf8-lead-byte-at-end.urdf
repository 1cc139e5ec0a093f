<robot name="r">
  <link name="a">
   Ô