{ Names AL does not know, and statements it cannot run: one error each. }
BEGIN names
  PROCEDURE lift(height);
    MOVE barm TO ⊗ + height*Z*inches;
  PROCEDURE raise(DISTANCE SCALAR by);
    MOVE barm TO ⊗ + by*Z;
  raise(1, 2);
  raise(3*deg);
  wiggle(2);
  x ← not_yet_assigned + 1;
  inches ← 3;
  AL_MOVE ← 1;
  MOVE yarm TO ⊗;
  MOVE bolt TO ⊗;
  AFFIX bolt_grasp TO beam;
  MOVE bolt_grasp TO ⊗;
  OPEN feeder TO 1*inches;
  bhand;
  RETURN 5;
  MOVE barm TO ⊗ WITH FORCE(Z WRT ⊗) = 1*ounces;
  MOVE barm TO ⊗ ON bhand > 1*inches DO ABORT("no");
  AFFIX ghost TO barm;
  time ← 3*seconds;
  PROCEDURE grasp(SCALAR w);
    RETURN w
END names.
