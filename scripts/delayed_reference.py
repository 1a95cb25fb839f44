#!/usr/bin/env python3
"""Independent high-precision reference for certificates of the loop with a
delayed, lagged actuator: one channel of the velocity controller on its
nominal plant, written here from the controller's recursions (not from the
crate's analysis code), in mpmath.

The loop (r = 0; sample k; ā the mean input acting over period k):

    e_k   = r - y_k
    I_k   = I_{k-1} + T e_k                      (backward rectangle, pi.rs)
    u_k   = -x̂2_k + kP e_k + kI I_k              (x̂ of sample k, built from
                                                   samples up to k-1: adrc.rs)
    a_k   = u_{k-d}                              (delay of d samples)
    ā_k   = L_k + μ (a_k - L_k),  L_{k+1} = L_k + ε (a_k - L_k)
            ε = 1 - e^{-T/τ}, μ = 1 - ετ/T        (first-order lag, mean over
                                                   the period; ā = a if no lag)
    x̂1_{k+1} = x̂1_k + (T/b)(x̂2_k + ā_k) + l1 (y_k - x̂1_k)
    x̂2_{k+1} = x̂2_k + l2 (y_k - x̂1_k)            (the observer is fed the input
                                                   acting on the plant: eso.rs,
                                                   actuator.rs' DelayLine)
    b (y_{k+1} - y_k) = T (ā_k + d̄_k)             (the plant, exact at the
                                                   samples for a held d̄)

From rest, with d̄_k = 1 for k >= 0 (a unit step in the disturbance, i.e. the
impulse Δd̄ = (1, 0, 0, ...) in its increments), the responses

    x̃2_k = d̄_k - x̂2_k,    e_k,    u_k + d̄_k

are the impulse responses h_k of the three signals to Δd̄. For each, the
script reports Σ_k |h_k|, max_k |h_k| and the dwell-window sum
Σ_w max_{wN-1 <= m <= (w+1)N-1} |h_m| (m < 0 skipped), and the spectral radius
of the closed loop, at mp.dps = 50.

How: h_k is obtained by running the scalar recursion above (shaped like the
controller's code, with the same ring buffer as DelayLine). The closed loop
is also written as an explicit matrix z_{k+1} = A z_k + B d̄_k,
z = [y, x̂1, x̂2, I_{k-1}, u_{k-1}, ..., u_{k-d}, L], checked against the
recursion, and used for the spectral radius and the tail.

Tail criterion. With z_∞ = (I - A)^{-1} B, h_k = C (z_k - z_∞) for every signal
(all three settle at zero), so for k >= K, h_k = Σ_j g_j λ_j^{k-K} with g_j the
modal contributions of z_K - z_∞ (mp.eig at 50 digits). Every 100 samples
(K = 99, 199, ...; K + 1 a multiple of N for N in {5, 20}) each signal is
tested:
  * closed form: the largest |λ_j| among the modes it sees (|g_j| above
    1e-40 of its ℓ1 sum so far) is a simple positive real λ_1, and the other
    seen modes have |λ_j| <= λ_1 and Σ_{j≠1} |g_j| < 0.1 |g_1| (1-λ_1)/(1+λ_1).
    Then |h_k| is strictly decreasing and of one sign for k >= K, so exactly
      Σ_{k>=K} |h_k| = |C (I - A)^{-1} (z_K - z_∞)|,
      sup_{k>=K} |h_k| = |h_K|,
      Σ_{w>=w0} window max = |C (I - A^N)^{-1} (z_K - z_∞)|  (K = w0 N - 1);
    the modes not seen can move these by at most 4 Σ_unseen |g_j|/(1-|λ_j|),
    which is required to be below 1e-32 of the sum.
  * else, bound: Σ_j |g_j|/(1-|λ_j|) (a bound on Σ_{k>=K} |h_k|) below 1e-32
    of the sum; the tail (k > K for the sums, windows w >= w0) is then
    dropped, an error of at most 3 times that bound.
The run stops at the first checkpoint where all three signals pass. Either
way the remaining tail is below 1e-30 relative.

Cross-checks (asserted): for every case, the matrix loop reproduces the
recursion for 300 samples, the closed forms reproduce h_K, and the x̃2
figures equal those of the observer's own 2x2 error recursion (which the
delay-compensated observer makes independent of d, τ, kP, kI); for a few
cases, the whole computation at mp.dps = 80, and the ℓ1 and window sums
rebuilt from the eigen-decomposition alone (h_k = Σ_j g_j λ_j^k, tail by
geometric series) at mp.dps = 80, agree to 1e-20 relative.

Cases: a fixed seed draws T, b, ω_c, ω_o/ω_c, the discretization and N, with
(d, τ) cycling over all 25 pairs; kP, kI, l1, l2 are the f64 values the crate
resolves (PiGains::Bandwidth: kP = 2bω_c, kI = bω_c²; Eso: forward Euler
l1 = 2ω_o T, l2 = bω_o² T as the crate evaluates them in f64, zero-order hold
l1 = 2(1 - e^{-ω_o T}), l2 = b (1 - e^{-ω_o T})² / T rounded to nearest from
50 digits), and the computation uses exactly those f64 values. Loops with
spectral radius >= 0.9995, and forward-Euler observers the crate refuses
(ω_o T >= 2), are dropped and listed on stderr. The paper's robot
(VelocityConfig::paper_experiment: T = 0.01, angular b = 0.2, kP 0.85,
kI 0.1; linear b = 7.7, kP 30.09, kI 0.24; l 71.34, η 254.47, forward Euler)
is always included, d in {0, 1, 2}, τ in {none, 0.01}, N in {5, 20}, even
though its linear channel's radius exceeds 0.9995.

Output: tests/data/delayed_reference.txt (see its header). Deterministic;
`pip install mpmath`, then `python3 scripts/delayed_reference.py` from the
repository root.
"""
import os
import random
import sys
import time

from mpmath import mp, mpf, matrix, eig, inverse, lu_solve, nstr, expm1, exp

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "data",
                   "delayed_reference.txt")
mp.dps = 50
SIGNALS = ("x2", "e", "u")
CHECK_EVERY = 100
SEEN = mpf("1e-40")
TAIL_REL = mpf("1e-32")


class Loop:
    """One case's parameters, all f64 (Python floats), converted exactly."""

    def __init__(self, t, b, kp, ki, l1, l2, d, tau, label):
        self.t, self.b, self.kp, self.ki, self.l1, self.l2 = t, b, kp, ki, l1, l2
        self.d, self.tau, self.label = d, tau, label


def lag_coefficients(t, tau):
    """ε (fraction of a command step reached by the period's end) and μ (its
    mean over the period); (1, 1) without a lag."""
    if tau is None:
        return mpf(1), mpf(1)
    x = mpf(t) / mpf(tau)
    eps = -expm1(-x)
    return eps, 1 - eps / x


def closed_loop(loop):
    """A, B (for d̄), and the output rows C, D of x̃2, e, u + d̄."""
    t, b, kp, ki = mpf(loop.t), mpf(loop.b), mpf(loop.kp), mpf(loop.ki)
    l1, l2 = mpf(loop.l1), mpf(loop.l2)
    d, lag = loop.d, loop.tau is not None
    eps, mu = lag_coefficients(loop.t, loop.tau)
    n = 4 + d + (1 if lag else 0)
    Y, X1, X2, IP, L = 0, 1, 2, 3, 4 + d

    def unit(i):
        v = [mpf(0)] * n
        v[i] = mpf(1)
        return v

    def comb(*terms):
        out = [mpf(0)] * n
        for c, v in terms:
            for i in range(n):
                out[i] += c * v[i]
        return out

    tb = t / b
    # u_k = -x̂2 + kP e + kI (I_{k-1} + T e), e = -y
    k_row = comb((-kp - ki * t, unit(Y)), (-1, unit(X2)), (ki, unit(IP)))
    a_row = k_row if d == 0 else unit(4 + d - 1)
    abar = comb((mu, a_row), (1 - mu, unit(L))) if lag else a_row
    rows = [None] * n
    rows[Y] = comb((1, unit(Y)), (tb, abar))
    rows[X1] = comb((1, unit(X1)), (tb, unit(X2)), (tb, abar), (l1, unit(Y)), (-l1, unit(X1)))
    rows[X2] = comb((1, unit(X2)), (l2, unit(Y)), (-l2, unit(X1)))
    rows[IP] = comb((1, unit(IP)), (-t, unit(Y)))
    for j in range(d):
        rows[4 + j] = k_row if j == 0 else unit(4 + j - 1)
    if lag:
        rows[L] = comb((1 - eps, unit(L)), (eps, a_row))
    A = matrix(rows)
    B = matrix([tb] + [mpf(0)] * (n - 1))
    C = {"x2": matrix([[-x for x in unit(X2)]]), "e": matrix([[-x for x in unit(Y)]]),
         "u": matrix([k_row])}
    D = {"x2": mpf(1), "e": mpf(0), "u": mpf(1)}
    return A, B, C, D


class Recursion:
    """The loop as scalar recursions, shaped like the controller's step."""

    def __init__(self, loop):
        self.t, self.b = mpf(loop.t), mpf(loop.b)
        self.kp, self.ki = mpf(loop.kp), mpf(loop.ki)
        self.l1, self.l2 = mpf(loop.l1), mpf(loop.l2)
        self.tb = self.t / self.b
        self.eps, self.mu = lag_coefficients(loop.t, loop.tau)
        self.lag, self.d = loop.tau is not None, loop.d
        self.y = self.x1 = self.x2 = self.ip = self.lagged = mpf(0)
        self.pending, self.head = [mpf(0)] * loop.d, 0

    def outputs(self):
        """h_k of x̃2, e, u + d̄ at the current sample (d̄ = 1)."""
        e = -self.y
        u = -self.x2 + self.kp * e + self.ki * (self.ip + self.t * e)
        return (1 - self.x2, e, u + 1)

    def acting(self, applied):
        if self.d == 0:
            arriving = applied
        else:
            arriving = self.pending[self.head]
            self.pending[self.head] = applied
            self.head = (self.head + 1) % self.d
        if not self.lag:
            return arriving
        step = arriving - self.lagged
        mean = self.lagged + step * self.mu
        self.lagged += step * self.eps
        return mean

    def step(self, dist):
        e = -self.y
        i = self.ip + self.t * e
        u = -self.x2 + self.kp * e + self.ki * i
        abar = self.acting(u)
        innovation = self.y - self.x1
        self.x1, self.x2 = (self.x1 + self.tb * (self.x2 + abar) + self.l1 * innovation,
                            self.x2 + self.l2 * innovation)
        self.y = self.y + self.tb * (abar + dist)
        self.ip = i

    def state(self):
        z = [self.y, self.x1, self.x2, self.ip]
        z += [self.pending[(self.head - j) % self.d] for j in range(1, self.d + 1)]
        if self.lag:
            z.append(self.lagged)
        return matrix(z)


def window_sum(h, n_win, last):
    """Σ over the windows w with (w+1)N - 1 <= last of the window maxima."""
    total, w = mpf(0), 0
    while (w + 1) * n_win - 1 <= last:
        total += max(h[max(w * n_win - 1, 0):(w + 1) * n_win])
        w += 1
    return total, w


def analyse(loop, windows, dps):
    """All figures of one loop at `dps` digits; `windows` the N to report."""
    with mp.workdps(dps):
        A, B, C, D = closed_loop(loop)
        n = A.rows
        lam, V = eig(A)
        rho = max(abs(x) for x in lam)
        if rho >= 1:
            return {"rho": rho}
        vinv = inverse(V)
        eye = mp.eye(n)
        z_inf = lu_solve(eye - A, B)
        an = {nw: eye - A ** nw for nw in windows}
        cv = {s: C[s] * V for s in SIGNALS}
        for s in SIGNALS:
            assert abs((C[s] * z_inf)[0] + D[s]) < mpf(10) ** (10 - dps), "signal does not settle"

        rec = Recursion(loop)
        # cross-check: the explicit matrix reproduces the recursion
        z = matrix(n, 1)
        probe = Recursion(loop)
        for _ in range(300):
            probe.step(1)
            z = A * z + B
            diff = max(abs(a - c) for a, c in zip(probe.state(), z))
            assert diff < mpf(10) ** (10 - dps) * (1 + max(abs(c) for c in z)), diff

        h = {s: [] for s in SIGNALS}
        k = 0
        while True:
            out = rec.outputs()
            for s, v in zip(SIGNALS, out):
                h[s].append(abs(v))
            if (k + 1) % CHECK_EVERY == 0:
                result = checkpoint(k, rec.state() - z_inf, h, lam, vinv, cv, A, C, eye, an,
                                    windows, dps)
                if result is not None:
                    result["rho"] = rho
                    result["samples"] = k + 1
                    return result
            rec.step(1)
            k += 1
            if k > 5_000_000:
                raise RuntimeError(f"{loop.label}: tail criterion never met")


def checkpoint(k, w, h, lam, vinv, cv, A, C, eye, an, windows, dps):
    """The three signals' figures if all pass the tail criterion at K = k
    (state deviation `w` = z_K - z_∞), else None."""
    q = vinv * w
    result = {}
    for s in SIGNALS:
        hk = (C[s] * w)[0]
        assert abs(hk - (h[s][k] if hk >= 0 else -h[s][k])) <= mpf(10) ** (15 - dps) * (
            1 + abs(hk)), "closed form disagrees with the recursion at K"
        g = [cv[s][j] * q[j] for j in range(len(lam))]
        total = sum(h[s][:k])
        if total == 0:
            return None
        seen = [j for j in range(len(lam)) if abs(g[j]) > SEEN * total]
        unseen = sum((abs(g[j]) / (1 - abs(lam[j])) for j in range(len(lam)) if j not in seen),
                     mpf(0))
        if 4 * unseen >= TAIL_REL * total:
            return None
        closed = False
        if seen:
            top = max(seen, key=lambda j: abs(lam[j]))
            lt = mp.re(lam[top])
            simple_real = (abs(mp.im(lam[top])) <= mpf(10) ** (10 - dps) and lt > 0
                           and all(j == top or abs(lam[j]) <= lt for j in seen))
            others = sum((abs(g[j]) for j in seen if j != top), mpf(0))
            closed = simple_real and others < abs(g[top]) * (1 - lt) / (1 + lt) / 10
        row = {}
        if closed:
            row["how"] = "closed"
            row["l1"] = total + abs((C[s] * lu_solve(eye - A, w))[0])
            row["sup"] = max(h[s][:k + 1])
            for nw in windows:
                head, w0 = window_sum(h[s], nw, k)
                assert w0 * nw - 1 == k
                row[("win", nw)] = head + abs((C[s] * lu_solve(an[nw], w))[0])
        else:
            bound = sum((abs(g[j]) / (1 - abs(lam[j])) for j in range(len(lam))), mpf(0))
            if bound >= TAIL_REL * total:
                return None
            row["how"] = "bound"
            row["l1"] = total + h[s][k]
            row["sup"] = max(h[s][:k + 1])
            for nw in windows:
                row[("win", nw)] = window_sum(h[s], nw, k)[0]
        result[s] = row
    return result


def modal_sums(loop, windows, samples, dps):
    """Second method: h_k = Re Σ_j g_j λ_j^k from the eigen-decomposition of
    A alone (no recursion), summed for k < samples, with the tail after it
    summed as geometric series of the modes (valid where the main method
    used its closed form; where it used the bound the tail is negligible)."""
    with mp.workdps(dps):
        A, B, C, D = closed_loop(loop)
        lam, V = eig(A)
        vinv = inverse(V)
        z_inf = lu_solve(mp.eye(A.rows) - A, B)
        q = vinv * (-z_inf)
        res = {}
        for s in SIGNALS:
            g = [(C[s] * V)[j] * q[j] for j in range(len(lam))]
            gk = list(g)  # g_j λ_j^k
            hs = []
            kk = samples - 1
            for k in range(samples):
                hs.append(abs(mp.re(sum(gk))))
                if k < kk:
                    gk = [x * l for x, l in zip(gk, lam)]
            # tail from K = samples - 1 (h_K included in the geometric sum)
            tail = abs(mp.re(sum(x / (1 - l) for x, l in zip(gk, lam))))
            res[(s, "l1")] = (sum(hs[:kk]), tail)
            for nw in windows:
                head = window_sum(hs, nw, kk)[0]
                wt = abs(mp.re(sum(x / (1 - l ** nw) for x, l in zip(gk, lam))))
                res[(s, "win", nw)] = (head, wt)
        return res


def estimation_error(loop, windows):
    """Third method, for x̃2 only: an observer fed the input acting on the
    plant has error dynamics of its own, x̃_{k+1} = F x̃_k with
    F = [[1 - l1, T/b], [-l2, 1]] and x̃_0 = (0, 1), whatever the delay, lag and
    PI gains. Summed until the state is below 1e-45 and the modes have
    decayed by 1e-45 (more than the 1e-20 this check asks)."""
    t, b, l1, l2 = mpf(loop.t), mpf(loop.b), mpf(loop.l1), mpf(loop.l2)
    f = matrix([[1 - l1, t / b], [-l2, 1]])
    rho = max(abs(x) for x in eig(f, left=False, right=False))
    steps = int(45 * mp.log(10) / -mp.log(rho)) + 1
    e1, e2, hs = mpf(0), mpf(1), []
    while len(hs) < steps or max(abs(e1), abs(e2)) > mpf("1e-45"):
        hs.append(abs(e2))
        e1, e2 = (1 - l1) * e1 + t / b * e2, e2 - l2 * e1
    out = {"l1": sum(hs), "sup": max(hs)}
    for nw in windows:
        out[("win", nw)] = window_sum(hs, nw, len(hs) - 1)[0]
    return out


def f64_cases():
    rng = random.Random(20240617)
    taus = [None, 0.005, 0.01, 0.02, 0.03]
    pairs = [(d, tau) for tau in taus for d in range(5)]
    cases, dropped = [], []
    for slot in range(40):
        d, tau = pairs[slot % len(pairs)]
        for _ in range(40):
            t = rng.choice([0.01, 0.02])
            b = float(f"{10 ** rng.uniform(-0.30103, 2.30103):.4g}")
            wc = round(10 ** rng.uniform(0, 1.60206), 2)
            wo = wc * round(rng.uniform(2, 6), 1)
            zoh = rng.random() < 0.5
            nw = rng.choice([5, 20])
            kp, ki = 2.0 * b * wc, b * wc * wc
            if zoh:
                with mp.workdps(50):
                    m = expm1(-mpf(wo) * mpf(t))
                    l1, l2 = float(-2 * m), float(mpf(b) * m * m / mpf(t))
            else:
                if wo >= 2.0 / t:
                    dropped.append(("euler refused", t, b, wc, wo, d, tau))
                    continue
                l1, l2 = (2.0 * wo) * t, (b * wo * wo) * t
            label = (f"seed slot {slot}: T={t} b={b} wc={wc} wo={wo} "
                     f"{'zoh' if zoh else 'euler'} d={d} tau={tau}")
            loop = Loop(t, b, kp, ki, l1, l2, d, tau, label)
            with mp.workdps(30):
                A = closed_loop(loop)[0]
                rho = max(abs(x) for x in eig(A, left=False, right=False))
            if rho >= 0.9995:
                dropped.append(("rho=" + nstr(rho, 8), t, b, wc, wo, d, tau))
                continue
            cases.append((loop, [nw]))
            break
        else:
            dropped.append(("slot gave up", slot, d, tau))
    return cases, dropped


def paper_cases():
    out = []
    for name, b, kp, ki in [("angular", 0.2, 0.85, 0.1), ("linear", 7.7, 30.09, 0.24)]:
        for d in (0, 1, 2):
            for tau in (None, 0.01):
                loop = Loop(0.01, b, kp, ki, 71.34 * 0.01, 254.47 * 0.01, d, tau,
                            f"paper {name} d={d} tau={tau}")
                out.append((loop, [5, 20]))
    return out


def fmt(x):
    return nstr(x, 20, min_fixed=-4, max_fixed=6)


def main():
    start = time.time()
    cases, dropped = f64_cases()
    cases = paper_cases() + cases
    lines = ["# T b kP kI l1 l2 d tau(0=none) N rho l1_x2 sup_x2 win_x2 l1_e sup_e win_e "
             "l1_u sup_u win_u  -- one loop of the velocity controller with a d-sample "
             "delay and a first-order lag tau; responses from rest to a unit step in the "
             "mean disturbance at sample 0 (= impulse responses to its increment) of "
             "x2~ = d - x2^, e = r - y and u + d: l1 = sum_k |h_k|, sup = max_k |h_k|, "
             "win = sum_w max_{wN-1<=m<=(w+1)N-1} |h_m|; rho = spectral radius; "
             "inputs are exact f64, outputs from mpmath at 50 digits "
             "(scripts/delayed_reference.py)"]
    results = []
    for loop, windows in cases:
        r = analyse(loop, windows, 50)
        if "x2" not in r:
            print(f"unstable, skipped: {loop.label}", file=sys.stderr)
            continue
        results.append((loop, windows, r))
        sep = estimation_error(loop, windows)
        for key, v in sep.items():
            assert abs(v - r["x2"][key]) < mpf("1e-20") * v, (loop.label, key)
        hows = "/".join(r[s]["how"] for s in SIGNALS)
        print(f"{loop.label}: rho={nstr(r['rho'], 8)} samples={r['samples']} tail={hows}",
              file=sys.stderr)
        for nw in windows:
            fields = [repr(loop.t), repr(loop.b), repr(loop.kp), repr(loop.ki), repr(loop.l1),
                      repr(loop.l2), str(loop.d), repr(loop.tau or 0.0), str(nw), fmt(r["rho"])]
            for s in SIGNALS:
                fields += [fmt(r[s]["l1"]), fmt(r[s]["sup"]), fmt(r[s][("win", nw)])]
            lines.append(" ".join(fields))
    for item in dropped:
        print("dropped:", *item, file=sys.stderr)

    # cross-checks: the paper's d = 2, τ = 0.01 channels and a few drawn loops
    picks = [results[i] for i in (5, 11)] + results[12:len(results):9]
    tol = mpf("1e-20")
    for loop, windows, r in picks:
        hi = analyse(loop, windows, 80)
        modal = modal_sums(loop, windows, r["samples"], 80)
        mp.dps = 80
        worst = mpf(0)
        for s in SIGNALS:
            for key in ["l1", "sup"] + [("win", nw) for nw in windows]:
                worst = max(worst, abs(hi[s][key] - r[s][key]) / abs(hi[s][key]))
        assert abs(hi["rho"] - r["rho"]) < tol
        mworst = mpf(0)
        for s in SIGNALS:
            keys = [("l1", (s, "l1"))] + [(("win", nw), (s, "win", nw)) for nw in windows]
            for key, mkey in keys:
                head, tail = modal[mkey]
                # where the bound was used the tail was dropped, not summed
                v = head + (tail if r[s]["how"] == "closed" else
                            (tail if key == "l1" else 0))
                mworst = max(mworst, abs(v - hi[s][key]) / abs(hi[s][key]))
        print(f"cross-check {loop.label}: dps 80 vs 50 {nstr(worst, 3)}, "
              f"modal vs recursion {nstr(mworst, 3)}", file=sys.stderr)
        assert worst < tol and mworst < tol, (worst, mworst)
        mp.dps = 50

    with open(OUT, "w") as f:
        f.write("\n".join(lines) + "\n")
    print(f"{len(lines) - 1} rows to {os.path.normpath(OUT)} in {time.time() - start:.1f} s",
          file=sys.stderr)


if __name__ == "__main__":
    main()
