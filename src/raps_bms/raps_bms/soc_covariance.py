"""The SOC estimator's covariance steps written out over its upper triangle (raps_bms.soc_estimator._IDX:
row by row, (i, j) with i <= j, in [SOC, b, d, ΔR, κ]), in the order the loops of a matrix form would
take them, so the numbers are those loops' bit for bit: unboxed under mypyc, ~4 times faster than over a
list (docs/PERFORMANCE.md, 2026-12-24).
"""
from __future__ import annotations


def propagate(covariance: tuple[float, ...], k_q: float, noise: tuple[float, ...]) -> tuple[float, ...]:
    """P = F P Fᵀ + Q with F = I + k_q e_SOC e_bᵀ: row SOC first (P_0j += k_q P_1j), then column SOC
    (P_00 += k_q P_01, updated), then the process noise on the diagonal (c0, c5, c9, c12, c14)."""
    c0, c1, c2, c3, c4, c5, c6, c7, c8, c9, c10, c11, c12, c13, c14 = covariance
    c0 += k_q * c1
    c1 += k_q * c5
    c2 += k_q * c6
    c3 += k_q * c7
    c4 += k_q * c8
    c0 += k_q * c1
    n0, n1, n2, n3, n4 = noise
    return (c0 + n0, c1, c2, c3, c4, c5 + n1, c6, c7, c8, c9 + n2, c10, c11, c12 + n3, c13, c14 + n4)


def kalman_gain(covariance: list[float], jacobian: tuple[float, float, float, float, float],
                r_meas: float) -> tuple[tuple[float, float, float, float, float], float, tuple[float, ...]]:
    """u = P Hᵀ, S = H P Hᵀ + R and P - u uᵀ / S (the gain is u / S): (u, S, the updated covariance)."""
    j0, j1, j2, j3, j4 = jacobian
    c0, c1, c2, c3, c4, c5, c6, c7, c8, c9, c10, c11, c12, c13, c14 = covariance
    u0 = 0.0 + c0 * j0 + c1 * j1 + c2 * j2 + c3 * j3 + c4 * j4
    u1 = 0.0 + c1 * j0 + c5 * j1 + c6 * j2 + c7 * j3 + c8 * j4
    u2 = 0.0 + c2 * j0 + c6 * j1 + c9 * j2 + c10 * j3 + c11 * j4
    u3 = 0.0 + c3 * j0 + c7 * j1 + c10 * j2 + c12 * j3 + c13 * j4
    u4 = 0.0 + c4 * j0 + c8 * j1 + c11 * j2 + c13 * j3 + c14 * j4
    s = r_meas + j0 * u0 + j1 * u1 + j2 * u2 + j3 * u3 + j4 * u4
    k0, k1, k2, k3, k4 = u0 / s, u1 / s, u2 / s, u3 / s, u4 / s
    return (u0, u1, u2, u3, u4), s, (c0 - k0 * u0, c1 - k0 * u1, c2 - k0 * u2, c3 - k0 * u3, c4 - k0 * u4,
                                     c5 - k1 * u1, c6 - k1 * u2, c7 - k1 * u3, c8 - k1 * u4,
                                     c9 - k2 * u2, c10 - k2 * u3, c11 - k2 * u4,
                                     c12 - k3 * u3, c13 - k3 * u4,
                                     c14 - k4 * u4)
