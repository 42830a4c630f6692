"""Analytic references of the accuracy study (continuum theory of the tubes).

- Eq. (2) of the paper integrated over the whole line in x (the infinite-tube
  energy per length, as `cntdem fig3` computes it), per unit length:
    V/len = rho_c^2 r^2 4 eps  int int [ sigma^12 63 pi/(256 t^11) - sigma^6 3 pi/(8 t^5) ] dth1 dth2
  with t^2 = r^2 + l^2 - 2 r l cos th2, l^2 = r^2 + L^2 - 2 r L cos th1 (the x
  integrals done exactly). The integrand is periodic and analytic in both
  angles, so the trapezoidal rule converges exponentially; the grid is
  checked against the Fig. 3 CSV of the C++ adaptive quadrature.
- Beam theory for the cantilever: the first bending frequency of a Timoshenko
  beam (shear GA, rotary inertia of the hollow walls), by finite elements
  refined until converged, and the Euler-Bernoulli value.
"""
import math

import numpy as np

ACCEL = 1.602176634e-19 / 1.66053906660e-27 * 1e-4  # A/ps^2 per eV/(A amu), as src/params/constants.hpp
SIGMA, EPS, A_CC = 3.851, 4.0e-3, 1.42
RHO_C = 4.0 / (3.0 * math.sqrt(3.0) * A_CC * A_CC)


def armchair_radius(n):
    return math.sqrt(3.0) * A_CC * math.sqrt(3.0) * n / (2 * math.pi)  # a sqrt(n^2+nm+m^2)/(2 pi), m = n


def eq2_per_length(r, L, n=1536):
    """Eq. (2), x over the whole line, eV per A of tube, centre distance L (A)."""
    th = np.linspace(-math.pi, math.pi, n, endpoint=False)
    h = 2 * math.pi / n
    c1 = np.cos(th)[:, None]
    c2 = np.cos(th)[None, :]
    l2 = r * r + L * L - 2 * r * L * c1
    t2 = r * r + l2 - 2 * r * np.sqrt(l2) * c2
    s6 = SIGMA ** 6
    f = s6 * s6 * 63 * math.pi / 256 / t2 ** 5.5 - s6 * 3 * math.pi / 8 / t2 ** 2.5
    return RHO_C ** 2 * r * r * 4 * EPS * f.sum() * h * h


def eq2_minimum(r, lo=None, hi=None, n=1536):
    """Centre distance L* (A) and energy per length (eV/A) at the Eq. (2) minimum."""
    lo = lo or 2 * r + 2.8
    hi = hi or 2 * r + 4.6
    g = 0.5 * (math.sqrt(5) - 1)
    a, b = lo, hi
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = eq2_per_length(r, c, n), eq2_per_length(r, d, n)
    while b - a > 1e-6:
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = eq2_per_length(r, c, n)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = eq2_per_length(r, d, n)
    L = 0.5 * (a + b)
    return L, eq2_per_length(r, L, n)


def _timoshenko_fe(n_el, h, EI, GA, mu, rot, clamped=True):
    """Lowest bending frequency (1/ps): linear Timoshenko elements, one-point shear."""
    nn = n_el + 1
    K = np.zeros((2 * nn, 2 * nn))
    Kb = EI / h * np.array([[0, 0, 0, 0], [0, 1, 0, -1], [0, 0, 0, 0], [0, -1, 0, 1]], float)
    B = np.array([-1 / h, -0.5, 1 / h, -0.5])
    Ke = Kb + GA * h * np.outer(B, B)
    for e in range(n_el):
        i = slice(2 * e, 2 * e + 4)
        K[i, i] += Ke
    M = np.empty(2 * nn)
    M[0::2] = mu * h
    M[1::2] = rot * h
    M[[0, 1, -2, -1]] *= 0.5
    keep = np.arange(2 if clamped else 0, 2 * nn)
    K = K[np.ix_(keep, keep)]
    mi = 1 / np.sqrt(M[keep])
    w2 = np.linalg.eigvalsh(mi[:, None] * K * mi[None, :])
    w2 = np.sort(w2[w2 > 0])
    return math.sqrt(w2[0] * ACCEL) / (2 * math.pi)


def timoshenko_cantilever_frequency(L, EI, GA, mu, rot):
    """Converged (Richardson over 200/400 elements, O(h^2)) first frequency, 1/ps."""
    f1 = _timoshenko_fe(200, L / 200, EI, GA, mu, rot)
    f2 = _timoshenko_fe(400, L / 400, EI, GA, mu, rot)
    return f2 + (f2 - f1) / 3


def euler_bernoulli_cantilever_frequency(L, EI, mu):
    lam = 1.8751040687119611
    return lam * lam / (2 * math.pi * L * L) * math.sqrt(EI / mu * ACCEL)


def hollow_rotary_radius2(walls=((5, 5), (10, 10), (15, 15))):
    """Rotary inertia per mass of thin walls about a diameter, r_w^2/2 mass-weighted (A^2)."""
    rs = [armchair_radius(n) for n, _ in walls]
    return sum(r ** 3 for r in rs) / (2 * sum(rs))  # wall mass ~ r
