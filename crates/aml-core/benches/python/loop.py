import time

start = time.perf_counter()
v = [0, 0, 0]
c = [1, 2, 3]
i = 0
while i < 1000000:
    v = [a + b * 0.5 for a, b in zip(v, c)]
    i = i + 1
print(time.perf_counter() - start)
