<!-- The hand-held recorder: a mocap body posed by the trajectory (the motion-capture rigid body) with the
     event camera (IMX636) and the frame camera (Basler). evlc_sim.mjscene sets the camera offsets and
     field of view from the calibration at load time. Included inside <worldbody>. -->
<mujoco>
  <body name="recorder" mocap="true" pos="0 0 1.5">
    <camera name="event_cam" mode="fixed" pos="0.03 -0.06 -0.02" fovy="25"/>
    <camera name="frame_cam" mode="fixed" pos="-0.03 -0.06 -0.02" fovy="35"/>
  </body>
</mujoco>
