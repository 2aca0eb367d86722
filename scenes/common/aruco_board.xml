<!-- The A1 ArUco board (evlc_sim.markers.ARUCO_A1: 36 markers of DICT_6X6_250 on 594 x 841 mm).
     Board frame: origin at the print centre, x right, y up, z out of the print. Included inside the
     board's <body>. -->
<mujoco>
  <geom name="aruco_backing" type="box" pos="0 0 -0.004" size="0.300 0.423 0.003" material="foam_board"/>
  <geom name="aruco_print" type="plane" size="0.297 0.4205 0.01" material="aruco_print"/>
  <site name="aruco_center" pos="0 0 0"/>
</mujoco>
