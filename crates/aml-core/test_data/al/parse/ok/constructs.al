{ AL's other statements: procedures, loops, concurrency, affixment, := and the
  comparison signs. }
BEGIN demo
  PROCEDURE lift(SCALAR height);
  BEGIN
    MOVE barm TO ⊗ + height*Z*inches DIRECTLY;
    RETURN
  END;

  FOR i ← 1 STEP 1 UNTIL 3 DO lift(i);
  FOR j := 1 TO 2 DO BEGIN k := j * 2 END;
  WHILE NOT (k ≥ 10) DO k ← k + 1;
  IF k ≠ 10 OR k <= 0 THEN ABORT("k went wrong") ELSE k ← 0;

  COBEGIN
    BEGIN MOVE barm TO A VIA B, C; SIGNAL at_a END;
    BEGIN WAIT at_a; CLOSE bhand TO 0.5*inches END
  COEND;

  AFFIX bolt TO barm RIGIDLY;
  MOVE barm TO D WITH TORQUE(Z WRT beam) = 0.2*ounces*inches;
  UNFIX bolt FROM barm;
  AFFIX beam TO table
END demo.
