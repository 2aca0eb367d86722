<!-- AprilGrid-like board (evlc_sim.markers.APRILGRID: 6 x 6 AprilTag 36h11 on a 0.7 m print) on a foam
     plate, with one LED at each corner, driven by microcontroller 0 (channels 0-3). Board frame: origin at
     the print centre, x right, y up, z out of the print (the LEDs emit along +z).
     Included inside the board's <body>. -->
<mujoco>
  <geom name="aprilgrid_plate" type="box" pos="0 0 -0.006" size="0.37 0.37 0.005" material="foam_board"/>
  <geom name="aprilgrid_print" type="plane" size="0.35 0.35 0.01" material="aprilgrid_print"/>
  <geom name="led_m0_c0_housing" class="led" pos="-0.355 0.355 0.004"/>
  <geom name="led_m0_c1_housing" class="led" pos="0.355 0.355 0.004"/>
  <geom name="led_m0_c2_housing" class="led" pos="0.355 -0.355 0.004"/>
  <geom name="led_m0_c3_housing" class="led" pos="-0.355 -0.355 0.004"/>
  <site name="led_m0_c0" pos="-0.355 0.355 0.0085"/>
  <site name="led_m0_c1" pos="0.355 0.355 0.0085"/>
  <site name="led_m0_c2" pos="0.355 -0.355 0.0085"/>
  <site name="led_m0_c3" pos="-0.355 -0.355 0.0085"/>
  <site name="aprilgrid_center" pos="0 0 0"/>
</mujoco>
