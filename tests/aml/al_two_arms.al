{ AL's concurrency on the two-arm cell (robots/dual): barm and yarm, COBEGIN ... COEND, and
  SIGNAL and WAIT between the branches. }
{! robot: ../../robots/dual/dual.toml }
{! world: ../worlds/dual_two_cubes.toml }

BEGIN two_arms
  PROCEDURE near(FRAME f, FRAME g);
    RETURN MAGNITUDE(f*nilvect - g*nilvect) < 0.01*inches;

  { Both arms move at once; yarm waits for barm's signal before its second move, so it
    starts it only after barm has arrived. }
  PROCEDURE TEST_cobegin_with_signal;
  BEGIN
    left ← FRAME(nilrot, VECTOR(8, 10, 6)*inches);
    right ← FRAME(nilrot, VECTOR(32, 10, 6)*inches);
    arrived ← false;
    COBEGIN
      BEGIN
        MOVE barm TO left WITH DURATION = 2*seconds;
        arrived ← true;
        SIGNAL at_left
      END;
      BEGIN
        MOVE yarm TO right;
        WAIT at_left;
        IF NOT arrived THEN ABORT("yarm went on before barm arrived");
        MOVE yarm TO right + 2*Z*inches
      END
    COEND;
    IF NOT near(barm, left) THEN ABORT("barm is not at left");
    IF NOT near(yarm, right + 2*Z*inches) THEN ABORT("yarm did not go on after the signal")
  END;

  { Each arm takes its cube at once, each hand reads its own opening. }
  PROCEDURE TEST_both_hands_grasp_at_once;
  BEGIN
    COBEGIN
      BEGIN
        OPEN bhand TO 1.5*inches;
        MOVE barm TO FRAME(nilrot, VECTOR(8, 10, 0.3)*inches) VIA FRAME(nilrot, VECTOR(8, 10, 3)*inches);
        CLOSE bhand TO 0*inches;
        MOVE barm TO ⊗ + 3*Z*inches
      END;
      BEGIN
        OPEN yhand TO 1.5*inches;
        MOVE yarm TO FRAME(nilrot, VECTOR(32, 10, 0.3)*inches) VIA FRAME(nilrot, VECTOR(32, 10, 3)*inches);
        CLOSE yhand TO 0*inches;
        MOVE yarm TO ⊗ + 3*Z*inches
      END
    COEND;
    IF bhand < 0.9*inches OR yhand < 0.9*inches THEN ABORT("a cube was dropped");
    { Each wrist feels its own cube's weight pull the hand down. }
    MOVE yarm TO ⊗ + 1*Z*inches ON FORCE(Z) > 0*ounces DO ABORT("yarm's cube pushes up");
    IF FORCE(Z) > 0*ounces THEN ABORT("barm feels no weight")
  END
END two_arms.
