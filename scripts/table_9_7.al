BEGIN insertion

{ set the variables }
bolt_diameter ← 0.5*inches;
bolt_height ← 1*inches;
tries ← 0;
grasped ← false;
{ Define base frames }
beam ← FRAME(ROT(Z, 90*deg), VECTOR(20, 15, 0)*inches);
feeder ← FRAME(nilrot, VECTOR(25, 20, 0)*inches);

{ Define feature frames }
bolt_grasp ← feeder * TRANS(nilrot, nilvect);
bolt_tip ← bolt_grasp * TRANS(nilrot, VECTOR(0, 0, 0.5)*inches);
beam_bore ← beam * TRANS(nilrot, VECTOR(0, 0, 1)*inches);

{ Define via points frames }
A ← feeder * TRANS(nilrot, VECTOR(0, 0, 5)*inches);
B ← feeder * TRANS(nilrot, VECTOR(0, 0, 8)*inches);
C ← beam_bore * TRANS(nilrot, VECTOR(0, 0, 5)*inches);
D ← beam_bore * TRANS(nilrot, bolt_height*Z);

{ Open the hand }
OPEN bhand TO bolt_diameter + 1*inches;

{ Position the hand just above the bolt }
MOVE barm TO bolt_grasp VIA A
    WITH APPROACH = -Z WRT feeder;

{ Attempt to grasp the bolt }
DO
    CLOSE bhand TO 0.9*bolt_diameter;
    IF bhand < bolt_diameter THEN BEGIN{ failed to grasp the bolt, try again }
        OPEN bhand TO bolt_diameter + 1*inches;
        MOVE barm TO  $\otimes$  - 1*Z*inches;
        END ELSE grasped = true;
        tries = tries + 1;
    UNTIL grasped OR (tries > 3);

{ Abort the operation if the bolt is not grasped in three tries. }
IF NOT grasped THEN ABORT("failed to grasp bolt");

{ Move the arm to B }
MOVE barm TO B
    VIA A
    WITH DEPARTURE = Z WRT feeder;

{ Move the arm to D }
MOVE barm TO D VIA C
    WITH APPROACH = -Z WRT beam_bore;

{ Check whether the hole is there }
MOVE barm TO  $\otimes$  - 0.1*Z*inches ON FORCE(Z) > 10*ounces
    DO ABORT("No hole");

{ Do insertion with compliance }
MOVE barm TO beam_bore DIRECTLY
    WITH FORCE(Z) = -10*ounces
    WITH FORCE(X) = 0*ounces
    WITH FORCE(Y) = 0*ounces
    WITH DURATION = 5*seconds;

END insertion.
