MODULE PointpathSeam
  ! pointpath: seam taught by pointing (robot base frame, mm, quaternion w x y z; blend 5.0 mm)
  CONST speeddata vTravel := [250,500,5000,1000];
  CONST speeddata vProcess := [50,500,5000,1000];
  CONST zonedata zSeam := [FALSE,2.50,3.75,3.75,0.375,3.75,0.375];
  CONST robtarget p0 := [[435.36,300.00,535.36],[0.270598,0.653281,-0.653281,-0.270598],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget p1 := [[400.00,300.00,500.00],[0.270598,0.653281,-0.653281,-0.270598],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget p2 := [[400.00,5.00,500.00],[0.270598,0.653281,-0.653281,-0.270598],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget p3 := [[405.00,0.00,500.00],[0.382683,0.923880,0.000000,0.000000],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget p4 := [[600.00,0.00,500.00],[0.382683,0.923880,0.000000,0.000000],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget p5 := [[600.00,35.36,535.36],[0.382683,0.923880,0.000000,0.000000],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  PROC main()
    MoveL p0, vTravel, fine, tool0; ! approach
    MoveL p1, vTravel, fine, tool0; ! seam start
    MoveL p2, vProcess, zSeam, tool0; ! seam
    MoveL p3, vProcess, zSeam, tool0; ! seam
    MoveL p4, vProcess, fine, tool0; ! seam end
    MoveL p5, vTravel, fine, tool0; ! retreat
  ENDPROC
ENDMODULE
