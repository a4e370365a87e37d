-- 1e5 x frame composition, as benches/python/frames.py: 4x4 homogeneous matrices (row-major
-- tables of 16), rotations from Euler angles in degrees (Z * Y * X).
local function eulerrot(ax, ay, az)
  local rx, ry, rz = math.rad(ax), math.rad(ay), math.rad(az)
  local cx, sx, cy, sy, cz, sz = math.cos(rx), math.sin(rx), math.cos(ry), math.sin(ry), math.cos(rz), math.sin(rz)
  -- rot_z @ rot_y @ rot_x, written out.
  return {
    cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx,
    sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx,
    -sy, cy * sx, cy * cx,
  }
end

local function frame(x, y, z, r)
  return {
    r[1], r[2], r[3], x,
    r[4], r[5], r[6], y,
    r[7], r[8], r[9], z,
    0, 0, 0, 1,
  }
end

local function mul(a, b)
  local m = {}
  for i = 0, 3 do
    for j = 1, 4 do
      local s = 0
      for k = 1, 4 do
        s = s + a[i * 4 + k] * b[(k - 1) * 4 + j]
      end
      m[i * 4 + j] = s
    end
  end
  return m
end

local start = os.clock()
local f = frame(0, 0, 0, eulerrot(0, 0, 0))
for _ = 1, 100000 do
  f = mul(f, frame(0.001, 0, 0, eulerrot(0.01, 0.02, 0.03)))
end
print(os.clock() - start)
