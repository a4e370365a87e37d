x ← 1
y ← 2;
z ← x # y;
IF x > 1 ABORT("no THEN");
DO x ← x + 1;
