-- 1e6 x aggregate arithmetic, as benches/python/loop.py: a new 3-vector each pass.
local start = os.clock()
local v = { 0, 0, 0 }
local c = { 1, 2, 3 }
local i = 0
while i < 1000000 do
  local next = {}
  for k = 1, #v do
    next[k] = v[k] + c[k] * 0.5
  end
  v = next
  i = i + 1
end
print(os.clock() - start)
