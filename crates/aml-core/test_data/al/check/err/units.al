{ Units and types that do not agree: each statement after the first three is one error. }
BEGIN units
  feeder ← FRAME(nilrot, VECTOR(25, 20, 0)*inches);
  e ← 2*inches;
  tries ← 0;
  a ← 1*inches + 2*deg;
  b ← VECTOR(1, 2, 3)*inches + VECTOR(1, 0, 0);
  c ← FRAME(nilrot, VECTOR(1, 2, 3));
  d ← ROT(Z, 90);
  e ← 3*seconds;
  IF 3*ounces > 2*inches THEN ABORT("no");
  f ← feeder * 2;
  g ← feeder + VECTOR(0, 0, 1);
  h ← 2*ounces*inches - 1*ounces;
  MOVE barm TO nilrot;
  MOVE barm TO feeder WITH DURATION = 3*inches;
  MOVE barm TO feeder WITH FORCE(Z) = 10*inches;
  MOVE barm TO feeder WITH TORQUE(Z) = 10*ounces;
  MOVE barm TO feeder WITH APPROACH = 3*Z*deg;
  MOVE barm TO feeder ON FORCE(Z) > 10*seconds DO ABORT("x");
  OPEN bhand TO 2*deg;
  IF tries THEN ABORT("a number is not a condition")
END units.
