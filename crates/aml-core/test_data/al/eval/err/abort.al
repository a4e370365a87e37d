{ ABORT ends the program; its message and the AL line are shown. }
BEGIN stop
  tries ← 4;
  IF tries > 3 THEN ABORT("failed to grasp bolt");
  PRINT("not reached")
END stop.
