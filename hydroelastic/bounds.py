"""Bounds printed in messages, rounded so that the number printed is itself accepted.

"allowed Tp 9-62.8 s" must accept Tp = 9 s: a lower bound is rounded up and an upper
bound down (inward), at a few significant digits (:func:`rounded`, :func:`inward`).
"""
from __future__ import annotations

import math


def rounded(x: float, direction: int, digits: int = 4) -> float:
    """``x`` at ``digits`` significant digits, rounded up (``direction`` > 0: the printed
    value is >= x) or down (< 0: <= x); 0 and non-finite values as they are."""
    x = float(x)
    if not math.isfinite(x) or x == 0:
        return x
    e = math.floor(math.log10(abs(x))) - digits + 1
    n = x / 10.0 ** e
    n = math.ceil(n - 1e-9) if direction > 0 else math.floor(n + 1e-9)
    v = float(f"{n}e{e}")
    if (direction > 0 and v < x) or (direction < 0 and v > x):
        v = float(f"{n + (1 if direction > 0 else -1)}e{e}")
    return v


def inward(lo: float, hi: float, digits: int = 4) -> str:
    """The range [lo, hi] as ``"a-b"`` with ``a`` >= lo and ``b`` <= hi (:func:`rounded`)."""
    return f"{rounded(lo, 1, digits):g}-{rounded(hi, -1, digits):g}"
