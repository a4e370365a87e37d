{ AL's frames, vectors, rotations and units computed without a robot; PRINT shows them. }
BEGIN frames
  { Table 9.2's beam and Table 9.3's bore. }
  beam ← FRAME(ROT(Z, 90*deg), VECTOR(20, 15, 0)*inches);
  beam_bore ← beam * TRANS(nilrot, VECTOR(0, 2, 3)*inches);
  PRINT("beam_bore", beam_bore);
  { A frame on a point, a vector in a frame's axes, a frame moved. }
  PRINT("point", beam * (VECTOR(1, 0, 0)*inches));
  PRINT("wrt", X WRT beam, -Z WRT beam);
  PRINT("moved", beam_bore - 1*Z*inches);
  { Rotations about any axis, composed; rotating a vector. }
  half ← ROT(VECTOR(1, 1, 0), 180*deg);
  PRINT("half turn", half * (VECTOR(1, 0, 0)*inches));
  PRINT("quarter twice", ROT(Z, 45*deg) * ROT(Z, 45*deg) * X);
  { Units convert into inches, degrees, ounces and seconds. }
  PRINT("units", 2.54*cm, PI*rad, 1*lbs, 250*msec, 2*feet);
  PRINT("torque", 2*ounces*inches + 3*inches*ounces);
  PRINT("speed", (6*inches) / (2*seconds));
  PRINT("trig", SIN(30*deg), ATAN2(1*inches, 1*inches), SQRT(4*inches*inches));
  { Procedures with typed parameters, loops and conditions. }
  PROCEDURE lifted(FRAME f, DISTANCE SCALAR by);
    RETURN f + by*Z;
  PRINT("lifted", lifted(beam, 2*inches));
  { A recursive procedure: its value's type is known once it has returned. }
  PROCEDURE fact(SCALAR k);
    IF k ≤ 1 THEN RETURN 1 ELSE RETURN k * fact(k - 1);
  PRINT("fact", fact(5), ABS(0 - fact(3)), MAGNITUDE(fact(2)*Z), fact(2)*inches + 1*inches);
  total ← 0*inches;
  FOR i ← 1 STEP 2 UNTIL 7 DO total ← total + i*inches;
  PRINT("total", total);
  n ← 0;
  DO n ← n + 1 UNTIL n ≥ 3;
  WHILE n < 10 DO n := n * 2;
  PRINT("n", n, n ≠ 12 AND NOT (n = 11), 2*inches ≤ 5*cm);
  IF total > 1*feet THEN PRINT("more than a foot") ELSE PRINT("under a foot")
END frames.
