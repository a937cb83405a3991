MODULE PointpathPath
  ! pointpath: linear path taught by pointing (robot base frame, mm, quaternion w x y z)
  CONST robtarget pApproach := [[364.64,-100.00,35.36],[0.270598,0.653281,0.653281,0.270598],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget pStart := [[400.00,-100.00,0.00],[0.270598,0.653281,0.653281,0.270598],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget pEnd := [[400.00,200.00,0.00],[0.270598,0.653281,0.653281,0.270598],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget pRetreat := [[364.64,200.00,35.36],[0.270598,0.653281,0.653281,0.270598],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST speeddata vTravel := [250,500,5000,1000];
  CONST speeddata vProcess := [50,500,5000,1000];
  PROC main()
    MoveL pApproach, vTravel, z5, tool0;
    MoveL pStart, vTravel, fine, tool0;
    MoveL pEnd, vProcess, fine, tool0;
    MoveL pRetreat, vTravel, z5, tool0;
  ENDPROC
ENDMODULE
