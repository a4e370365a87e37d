{ A rotation about the zero vector: the AL runtime's error, raised where ROT was called. }
BEGIN bad
  r ← ROT(VECTOR(0, 0, 0), 90*deg)
END bad.
