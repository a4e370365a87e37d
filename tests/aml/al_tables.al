{ AL tests: aml test runs every TEST_ procedure of an AL file, each on a fresh cell, and a
  test fails when it ABORTs. Here the statements of the textbook's Tables 9.2 to 9.6 run on
  the default workcell, where its feeder, bolt and beam are as those tables place them.
  Directives are comments of the form: }
{! timeout: 120 }

BEGIN tables
  { Table 9.2: base frames }
  base ← FRAME(nilrot, VECTOR(20, 0, 15)*inches);
  beam ← FRAME(ROT(Z, 90*deg), VECTOR(20, 15, 0)*inches);
  feeder ← FRAME(nilrot, VECTOR(25, 20, 0)*inches);

  { Table 9.3: feature frames }
  T6 ← base * TRANS(ROT(X, 180*deg), VECTOR(15, 0, 0)*inches);
  E ← T6 * TRANS(nilrot, VECTOR(0, 0, 5)*inches);
  bolt_tip ← feeder * TRANS(nilrot, nilvect);
  bolt_grasp ← bolt_tip * TRANS(nilrot, VECTOR(0, 0, 1)*inches);
  beam_bore ← beam * TRANS(nilrot, VECTOR(0, 2, 3)*inches);

  { Table 9.4's via point A, as Table 9.7 defines it; and points over the bore. }
  A ← feeder * TRANS(nilrot, VECTOR(0, 0, 5)*inches);
  over_bore ← beam_bore * TRANS(nilrot, VECTOR(0, 0, 4)*inches);
  at_mouth ← beam_bore * TRANS(nilrot, VECTOR(0, 0, 1.5)*inches);

  { Whether two frames are at one place. }
  PROCEDURE near(FRAME f, FRAME g);
    RETURN MAGNITUDE(f*nilvect - g*nilvect) < 0.01*inches;

  PROCEDURE TEST_table_9_3_frames;
  BEGIN
    IF NOT near(E, FRAME(nilrot, VECTOR(35, 0, 10)*inches)) THEN ABORT("E is not 5 in below T6");
    IF NOT near(beam_bore, FRAME(nilrot, VECTOR(18, 15, 3)*inches)) THEN ABORT("beam_bore misplaced")
  END;

  PROCEDURE TEST_table_9_4_motion;
  BEGIN
    OPEN bhand TO 2.5*inches;
    { Move arm from rest to frame A and then to bolt_grasp }
    MOVE barm TO A;
    IF NOT near(⊗, A) THEN ABORT("not at A");
    MOVE barm TO bolt_grasp;
    IF NOT near(barm, bolt_grasp) THEN ABORT("not at bolt_grasp");
    { Another way of specifying the above movement }
    MOVE barm TO A;
    MOVE barm TO bolt_grasp VIA A;
    IF NOT near(⊗, bolt_grasp) THEN ABORT("not at bolt_grasp by A");
    { Move along the current Z axis by 1 inch, i.e., move relative }
    MOVE barm TO A;
    MOVE barm TO ⊗ - 1*Z*inches;
    IF NOT near(⊗, A - 1*Z*inches) THEN ABORT("not 1 in below A")
  END;

  PROCEDURE TEST_tables_9_5_and_9_6_insert;
  BEGIN
    { Table 9.5: open the hand to 2.5 inches, take the bolt, move from bolt_grasp to A }
    OPEN bhand TO 2.5*inches;
    MOVE barm TO bolt_grasp VIA A;
    CLOSE bhand TO 0.25*inches;
    IF bhand < 0.45*inches THEN ABORT("no bolt between the fingers");
    MOVE barm TO A
    WITH DEPARTURE = Z WRT feeder
    WITH DURATION = 5*seconds;
    IF NOT near(⊗, A) THEN ABORT("not at A");
    IF bhand < 0.45*inches THEN ABORT("the bolt was lost");
    { Over the bore, the bolt's tip 0.5 in above its mouth }
    MOVE barm TO at_mouth VIA over_bore;
    { Table 9.6: test for presence of hole with force sensing }
    MOVE barm TO ⊗ -1*Z*inches ON FORCE(Z) > 10*ounces
    DO ABORT("No Hole");
    { Insert bolt, exert downward force while complying side forces }
    MOVE barm TO beam_bore
    WITH FORCE(Z) = -10*ounces WITH FORCE(X) = 0*ounces
    WITH FORCE(Y) = 0*ounces WITH DURATION = 3*seconds;
    { The fingertips rest on the beam with the bolt 1 in down the bore, pressing 10 ounces:
      the hand feels the beam push back up. }
    IF FORCE(Z) < 9*ounces OR FORCE(Z) > 11*ounces THEN ABORT("not pressing 10 ounces");
    IF MAGNITUDE(VECTOR(FORCE(X), FORCE(Y), 0*ounces)) > 1*ounces THEN ABORT("side force left");
    IF NOT near(⊗, beam_bore) THEN ABORT("the hand is not at the bore's mouth")
  END;

  { AFFIX: the bolt's tip goes with the hand that holds it, and MOVE moves it. }
  PROCEDURE TEST_affixed_frames;
  BEGIN
    OPEN bhand TO 2.5*inches;
    MOVE barm TO bolt_grasp VIA A;
    CLOSE bhand TO 0.25*inches;
    AFFIX bolt_tip TO barm RIGIDLY;
    MOVE barm TO A;
    IF NOT near(bolt_tip, A - 1*Z*inches) THEN ABORT("the tip did not come along");
    { The tip to 1 in above the bore's mouth: the arm moves so that it arrives. }
    MOVE bolt_tip TO beam_bore + 1*Z*inches VIA over_bore;
    IF NOT near(bolt_tip, beam_bore + 1*Z*inches) THEN ABORT("the tip is not over the bore");
    IF NOT near(⊗, beam_bore + 2*Z*inches) THEN ABORT("the hand is not 1 in above the tip");
    { Unfixed, the variable keeps where it was and no longer follows. }
    UNFIX bolt_tip;
    MOVE barm TO over_bore;
    IF NOT near(bolt_tip, beam_bore + 1*Z*inches) THEN ABORT("the unfixed tip moved")
  END;

  { The textbook's example of AFFIX (section 9.3), as it writes it: beam_bore affixed to
    beam and placed by the assignment after; moving the beam moves the bore with it. }
  PROCEDURE TEST_a_frame_affixed_to_a_frame;
  BEGIN
    AFFIX beam_bore TO beam RIGIDLY;
    beam_bore = FRAME(nilrot, VECTOR(1,0,0)*inches);
    IF NOT near(beam_bore, FRAME(nilrot, VECTOR(1, 0, 0)*inches)) THEN ABORT("the bore is not where it was put");
    { The beam 2 in along Y and turned a half turn: 20 in along and 15 across of it }
    beam ← FRAME(ROT(Z, 180*deg), VECTOR(20, 17, 0)*inches);
    IF NOT near(beam_bore, FRAME(ROT(Z, 90*deg), VECTOR(35, -2, 0)*inches)) THEN ABORT("the bore did not follow");
    UNFIX beam_bore;
    beam ← FRAME(nilrot, nilvect);
    IF NOT near(beam_bore, FRAME(nilrot, VECTOR(35, -2, 0)*inches)) THEN ABORT("the unfixed bore moved")
  END;

  { A feature of a part the hand holds: affixed to the part, which is affixed to the hand;
    moving the feature moves the arm. Assigning an affixed frame moves where it is held. }
  PROCEDURE TEST_a_chain_of_affixed_frames;
  BEGIN
    OPEN bhand TO 2.5*inches;
    MOVE barm TO bolt_grasp VIA A;
    CLOSE bhand TO 0.25*inches;
    bolt ← bolt_tip;
    AFFIX bolt TO barm;
    collar ← bolt * TRANS(nilrot, VECTOR(0, 0, 0.5)*inches);
    AFFIX collar TO bolt;
    MOVE barm TO A;
    MOVE collar TO beam_bore + 2*Z*inches VIA over_bore;
    IF NOT near(collar, beam_bore + 2*Z*inches) THEN ABORT("the collar is not over the bore");
    IF NOT near(bolt, beam_bore + 1.5*Z*inches) THEN ABORT("the bolt did not come along");
    IF NOT near(⊗, beam_bore + 2.5*Z*inches) THEN ABORT("the hand is not 1 in above the tip");
    { Held 1 in lower than it was: the collar follows, and so does a move of it. }
    bolt ← bolt - 1*Z*inches;
    IF NOT near(collar, beam_bore + 1*Z*inches) THEN ABORT("the collar did not follow the bolt");
    MOVE collar TO beam_bore + 3*Z*inches;
    IF NOT near(⊗, beam_bore + 4.5*Z*inches) THEN ABORT("the hand did not carry the bolt 1 in lower")
  END;

  { The signs of force: WITH FORCE(axis) = f is what the hand applies along the axis, and
    FORCE(axis) what it feels (Table 9.7 presses with FORCE(Z) = -10*ounces and watches for
    FORCE(Z) > 10*ounces). In free space a compliant axis seeks contact towards its
    set-point; against the feeder's fence the hand pushing -X feels +X. }
  PROCEDURE TEST_force_signs;
  BEGIN
    high ← FRAME(nilrot, VECTOR(25, 20, 5)*inches);
    MOVE barm TO high;
    MOVE barm TO high WITH FORCE(X) = 5*ounces WITH FORCE(-Y) = 5*ounces WITH DURATION = 2*seconds;
    IF NOT near(⊗, high + VECTOR(0.5, -0.5, 0)*inches) THEN ABORT("did not seek along +X and -Y");
    MOVE barm TO high;
    MOVE barm TO high WITH TORQUE(Z) = 5*ounces*inches WITH DURATION = 2*seconds;
    IF MAGNITUDE(⊗ * (X*inches) - high * (VECTOR(COS(10*deg), SIN(10*deg), 0)*inches)) > 0.01*inches THEN
      ABORT("did not turn 10 degrees about +Z");
    CLOSE bhand TO 0*inches;
    beside ← FRAME(nilrot, VECTOR(26.6, 20, 0.25)*inches);
    MOVE barm TO beside + 3*Z*inches;
    MOVE barm TO beside;
    MOVE barm TO beside WITH FORCE(X) = -5*ounces WITH DURATION = 6*seconds;
    IF FORCE(X) < 4.5*ounces OR FORCE(X) > 5.5*ounces THEN ABORT("the fence's push is not felt along +X")
  END
END tables.
