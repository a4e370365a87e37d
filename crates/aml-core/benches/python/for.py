import time


def total(n):
    s = 0
    for i in range(1, n + 1):
        s = s + i * 2
    return s


start = time.perf_counter()
total(1000000)
print(time.perf_counter() - start)
