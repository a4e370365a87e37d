{ The AL statements of the textbook's Tables 9.2 to 9.6, as printed there. Its file sets
  Tables 9.2 and 9.4 in Markdown and LaTeX (italic names, escaped stars, a formula for the
  relative move); here they are the plain AL the tables show, and Table 9.3's fourth line
  has the semicolon it lacks. }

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

{ Table 9.4: motion }
{ Move arm from rest to frame A and then to bolt_grasp }
MOVE barm TO A;
MOVE barm TO bolt_grasp;
{ Another way of specifying the above movement }
MOVE barm TO bolt_grasp VIA A;
{ Move along the current Z axis by 1 inch, i.e., move relative }
MOVE barm TO ⊗ - 1*Z*inches;

{ Table 9.5: motion with constraints, the hand }
{ Move arm from bolt-grasp to A }
MOVE barm TO A
WITH DEPARTURE = Z WRT feeder
WITH DURATION = 5*seconds;

{ Open the hand to 2.5 inches }
OPEN bhand TO 2.5*inches;

{ Table 9.6: force sensing and compliant motion }
{ Test for presence of hole with force sensing }
MOVE barm TO $\otimes$ -1*Z*inches ON FORCE(Z) > 10*ounces
DO ABORT("No Hole");

{ Insert bolt, exert downward force while complying side forces }
MOVE barm TO beam_bore
WITH FORCE(Z) = -10*ounces WITH FORCE(X) = 0*ounces
WITH FORCE(Y) = 0*ounces WITH DURATION = 3*seconds;
