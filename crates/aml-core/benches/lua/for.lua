-- 1e6 x a FOR loop in a subroutine, as benches/python/for.py; prints its own elapsed CPU seconds.
local function total(n)
  local s = 0
  for i = 1, n do
    s = s + i * 2
  end
  return s
end

local start = os.clock()
total(1000000)
print(os.clock() - start)
