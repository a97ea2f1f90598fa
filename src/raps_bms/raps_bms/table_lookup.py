"""One value of a look-up table, as numpy.interp gives it (the Rint pack's OCV over SOC, seed 000)."""
from __future__ import annotations


def table_value(x: float, xs: list[float], ys: list[float]) -> float:
    """numpy.interp(x, xs, ys) of one value, bit for bit (its binary search and formula, flat beyond the
    ends), without numpy's per-call overhead (~0.7 us, ten calls a step for a Rint pack)."""
    if x != x:
        return x
    n = len(xs)
    if x < xs[0]:
        return ys[0]
    if x > xs[n - 1]:
        return ys[n - 1]
    if x == xs[n - 1]:
        return ys[n - 1]
    # The interval xs[lo] <= x < xs[lo + 1], found from a guess on an even grid (the OCV table's, its
    # first point aside) and walked to: the interval numpy's binary search finds.
    span = xs[n - 1] - xs[0]
    lo = int((x - xs[0]) / span * (n - 1)) if span > 0.0 else 0
    lo = 0 if lo < 0 else (n - 2 if lo > n - 2 else lo)
    while xs[lo] > x:
        lo -= 1
    while xs[lo + 1] <= x:
        lo += 1
    if xs[lo] == x:
        return ys[lo]
    slope = (ys[lo + 1] - ys[lo]) / (xs[lo + 1] - xs[lo])
    value = slope * (x - xs[lo]) + ys[lo]
    if value != value:
        value = slope * (x - xs[lo + 1]) + ys[lo + 1]
        if value != value and ys[lo] == ys[lo + 1]:
            value = ys[lo]
    return value
