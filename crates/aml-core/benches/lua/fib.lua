-- fib(25), recursive, as benches/python/fib.py; prints its own elapsed CPU seconds.
local function fib(n)
  if n < 2 then
    return n
  end
  return fib(n - 1) + fib(n - 2)
end

local start = os.clock()
fib(25)
print(os.clock() - start)
