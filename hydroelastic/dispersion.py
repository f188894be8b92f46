"""Linear wave dispersion, omega^2 = g k tanh(k h) (deep water: omega^2 = g k)."""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq


def wavenumber(omega: float, g: float = 9.81, depth: float = math.inf) -> float:
    """Wave number k (rad/m) of frequency omega (rad/s) in water of the given depth."""
    if not omega > 0:
        raise ValueError(f"wave frequency omega = {omega} rad/s must be > 0")
    k_deep = omega ** 2 / g
    if math.isinf(depth) or k_deep * depth > 20:
        return k_deep
    f = lambda k: g * k * math.tanh(k * depth) - omega ** 2
    return brentq(f, 1e-12, 10 * k_deep + 10 / depth, xtol=1e-14, rtol=1e-14)


def frequency_from_wavelength(wavelength: float, g: float = 9.81,
                              depth: float = math.inf) -> float:
    """Frequency omega (rad/s) of a wave of the given length (m)."""
    if not wavelength > 0:
        raise ValueError(f"wavelength = {wavelength} m must be > 0")
    k = 2 * math.pi / wavelength
    return math.sqrt(g * k * (1.0 if math.isinf(depth) else math.tanh(k * depth)))


def wavelength_from_frequency(omega: float, g: float = 9.81, depth: float = math.inf) -> float:
    return 2 * math.pi / wavenumber(omega, g, depth)


def lambda_grid(first: float, last: float, count: int) -> np.ndarray:
    return np.linspace(first, last, count)
