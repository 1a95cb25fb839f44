#!/usr/bin/env python3
"""Independent reference for tests/mass.rs: the mass margins of the paper's
linear channel (m = 7.7 kg, kP 30.09, kI 0.24, l 71.34, eta 254.47, T = 0.01 s),
from 50-digit eigenvalues (mpmath) of the loop written from its recursions,
bisected to the stability boundary. `pip install mpmath`, then run it."""
from mpmath import mp, matrix, eig, mpf, polyroots

mp.dps = 50
kp, ki, b, t = mpf("30.09"), mpf("0.24"), mpf("7.7"), mpf("0.01")
l, eta = mpf("71.34"), mpf("254.47")


def sampled_radius(bp, l1, l2):
    cols = []
    for j in range(4):
        s = [mpf(0)] * 4
        s[j] = mpf(1)
        ip, e, x1my, x2 = s
        y = -e
        x1 = x1my + y
        i = ip + t * e
        u = -x2 + kp * e + ki * i
        yn = y + t / bp * u
        x1n = x1 + t / b * (x2 + u) + l1 * (y - x1)
        x2n = x2 + l2 * (y - x1)
        cols.append([i, -yn, x1n - yn, x2n])
    m = matrix(4, 4)
    for j in range(4):
        for i in range(4):
            m[i, j] = cols[j][i]
    return max(abs(z) for z in eig(m, left=False, right=False))


def continuous_stable(bp):
    c = [b * bp, b * bp * l + kp * b, b * (eta + kp * l + ki), kp * eta + ki * b * l, ki * eta]
    return max(r.real for r in polyroots(c, maxsteps=200, extraprec=200)) < 0


def edge(stable, inside, outside):
    for _ in range(80):
        mid = (inside + outside) / 2
        if stable(mid):
            inside = mid
        else:
            outside = mid
    return inside


euler = (l * t, eta * t)
# the zero-order-hold gains as the crate computes them (printed by the crate)
zoh = (mpf("5.123865833986678e-1"), mpf("1.8187623868763427e0"))
for name, (l1, l2) in [("euler", euler), ("zoh", zoh)]:
    stable = lambda bp: sampled_radius(mpf(bp), l1, l2) < 1
    print(name, "min", edge(stable, b, mpf("0.01")), "max", edge(stable, b, mpf(10000)))
print("continuous max", edge(continuous_stable, b, mpf(10000)))
