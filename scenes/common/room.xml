<!-- The recording room: 15 m (x) x 10 m (y) x 3 m, floor at z = 0, lit from the ceiling.
     Included inside <worldbody>. Walls: east x = +7.5 (faces -x), west x = -7.5, north y = +5, south y = -5. -->
<mujoco>
  <light name="ceiling_light" directional="true" pos="0 0 3" dir="0.35 0.25 -0.9" diffuse="0.5 0.5 0.5"
         specular="0 0 0" ambient="0 0 0" castshadow="false"/>
  <geom name="floor" type="plane" size="7.5 5 0.1" material="floor"/>
  <geom name="ceiling" type="box" pos="0 0 3.05" size="7.6 5.1 0.05" material="ceiling"/>
  <geom name="wall_east" type="box" pos="7.55 0 1.5" size="0.05 5.1 1.55"/>
  <geom name="wall_west" type="box" pos="-7.55 0 1.5" size="0.05 5.1 1.55"/>
  <geom name="wall_north" type="box" pos="0 5.05 1.5" size="7.6 0.05 1.55"/>
  <geom name="wall_south" type="box" pos="0 -5.05 1.5" size="7.6 0.05 1.55"/>
  <geom name="skirting_east" type="box" pos="7.49 0 0.05" size="0.01 5 0.05" material="wall_trim"/>
  <geom name="skirting_west" type="box" pos="-7.49 0 0.05" size="0.01 5 0.05" material="wall_trim"/>
  <geom name="skirting_north" type="box" pos="0 4.99 0.05" size="7.5 0.01 0.05" material="wall_trim"/>
  <geom name="skirting_south" type="box" pos="0 -4.99 0.05" size="7.5 0.01 0.05" material="wall_trim"/>
  <geom name="door_north" type="box" pos="-3 4.985 1.05" size="0.5 0.015 1.05" material="door"/>
  <geom name="door_west" type="box" pos="-7.485 2.5 1.05" size="0.015 0.5 1.05" material="door"/>
  <geom name="poster_north" type="box" pos="2.5 4.985 1.6" size="0.6 0.012 0.4" material="poster"/>
  <geom name="poster_south" type="box" pos="-1.5 -4.985 1.6" size="0.8 0.012 0.5" material="poster"/>
  <geom name="poster_west" type="box" pos="-7.485 -2 1.5" size="0.012 0.7 0.5" material="poster"/>
  <geom name="cable_tray_east" type="box" pos="7.45 0 2.6" size="0.05 4.9 0.03" material="wall_trim"/>
</mujoco>
