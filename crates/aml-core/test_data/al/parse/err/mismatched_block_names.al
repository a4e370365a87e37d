BEGIN insertion
  x ← 1;
  BEGIN y ← 2 END z
END assembly.
