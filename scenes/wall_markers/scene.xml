<!-- Wall markers (static and translation scenarios, paper Sec. 3.2): the AprilGrid-like board with its
     four corner LEDs and the A1 ArUco board, hung side by side on the east wall (x = 7.5 m, facing -x),
     so the recorder can walk along the optic axis from 15 m to 2 m. -->
<mujoco model="wall_markers">
  <include file="../common/visual.xml"/>
  <include file="../common/materials.xml"/>
  <worldbody>
    <include file="../common/room.xml"/>
    <include file="../common/recorder.xml"/>
    <body name="aprilgrid" pos="7.48 -0.55 1.50" xyaxes="0 -1 0 0 0 1">
      <include file="../common/aprilgrid_board.xml"/>
    </body>
    <body name="aruco_board" pos="7.48 0.55 1.40" xyaxes="0 -1 0 0 0 1">
      <include file="../common/aruco_board.xml"/>
    </body>
  </worldbody>
</mujoco>
