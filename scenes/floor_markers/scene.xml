<!-- Floor markers (rotation scenario, paper Sec. 3.2): the same two boards lying face up on the floor;
     the recorder stands 2-3 m away and mainly rotates about its camera centre to keep them in view. -->
<mujoco model="floor_markers">
  <include file="../common/visual.xml"/>
  <include file="../common/materials.xml"/>
  <worldbody>
    <include file="../common/room.xml"/>
    <include file="../common/recorder.xml"/>
    <body name="aprilgrid" pos="1.0 -0.5 0.012" xyaxes="0 1 0 -1 0 0">
      <include file="../common/aprilgrid_board.xml"/>
    </body>
    <body name="aruco_board" pos="1.0 0.5 0.008" xyaxes="0 1 0 -1 0 0">
      <include file="../common/aruco_board.xml"/>
    </body>
  </worldbody>
</mujoco>
