"""The reference "plain monolithic script": the modal model written without FMI.

What an engineer would write for the paper's IRF method on the uniform barge, sharing
no code with the FMU runtime (``fmus/``): the case's numbers and the database's
arrays (read with xarray), the analytic free-free modes written out, generalised
matrices by Gauss quadrature, the wet modes of (M + A_inf, K + C_h), the exact step
of each damped wet mode for a load linear over the step (matrix exponential), the
radiation memory as a convolution of the IRF with the velocity history (weights
int K over each held interval, trapezoidal = exact for the piecewise-linear IRF),
numpy arrays and one loop.  The coupling is the co-simulation default's explicitly:
the memory force at t_n+1 from the history with the linearly extrapolated step-mean
velocity, the structure loaded by a force ramped from F_n to F_n+1.

    python benchmarks/plain.py [--steps N] [--dt 0.05] [--memory 120] [--lol 1]

prints steps/s and writes nothing; :func:`run_plain` returns the midship VBM series.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
import scipy.linalg as sla
from scipy.optimize import brentq

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def _free_free_roots(n):
    f = lambda b: math.cos(b) * math.cosh(b) - 1.0
    return [brentq(f, (k + 0.5) * math.pi - 0.3, (k + 0.5) * math.pi + 0.3, xtol=1e-14)
            for k in range(1, n + 1)]


def _modes(x, L, x_g, roots, deriv=0):
    """Heave, pitch and the elastic free-free modes (W(0) = 2, int W^2 = L) at x."""
    out = [np.full_like(x, 1.0 if deriv == 0 else 0.0),
           (x - x_g) if deriv == 0 else np.full_like(x, 1.0 if deriv == 1 else 0.0)]
    for bl in roots:
        a = bl / L
        K = (math.cos(bl) - math.cosh(bl)) / (math.sin(bl) - math.sinh(bl))
        ax = a * x
        c, s, ch, sh = np.cos(ax), np.sin(ax), np.cosh(ax), np.sinh(ax)
        w = [c + ch - K * (s + sh), -s + sh - K * (c + ch), -c + ch - K * (-s + sh),
             s + sh - K * (c + ch)][deriv]
        out.append(a ** deriv * w)
    return np.array(out)


def setup(case_name="paper_barge", dt=0.05, memory=120.0, lol=1.0):
    """Everything the loop needs, as plain arrays."""
    from hydroelastic.case import resolve
    from hydroelastic.hydrodynamics.database import load_database
    case = resolve(case_name)
    ds = load_database(case, "modal", build=False)
    L, x0 = case.x_fore - case.x_aft, case.x_aft
    m = case.rho * case.breadth * case.draft            # displacement mass (kg/m)
    EI, kf = float(case.bending_stiffness), case.rho * case.g * case.breadth
    x_g = x0 + L / 2
    roots = _free_free_roots(case.n_elastic_modes)
    gx, gw = np.polynomial.legendre.leggauss(200)
    edges = np.linspace(x0, x0 + L, 9)
    xq = np.concatenate([0.5 * (b + a) + 0.5 * (b - a) * gx for a, b in zip(edges, edges[1:])])
    wq = np.concatenate([0.5 * (b - a) * gw for a, b in zip(edges, edges[1:])])
    W = _modes(xq - x0, L, x_g - x0, roots)
    W2 = _modes(xq - x0, L, x_g - x0, roots, 2)
    Ms = (W * wq * m) @ W.T
    Ks = (W2 * wq * EI) @ W2.T
    Ch = (W * wq * kf) @ W.T
    dofs = [str(d) for d in ds["radiating_dof"].values]
    sel = dict(influenced_dof=dofs, radiating_dof=dofs)
    A_inf = ds["added_mass_inf"].sel(**sel).values
    Mt, Kt = Ms + A_inf, Ks + Ch
    lam, psi = sla.eigh(Kt, Mt)                           # wet modes, psi' Mt psi = I
    omega = np.sqrt(np.maximum(lam, 0.0))
    share = np.abs(np.einsum("ij,ij->j", psi[:2], (Mt @ psi)[:2]))
    zeta = np.full(omega.size, case.damping_ratio)
    zeta[np.argsort(-share)[:2]] = 0.0                    # the two rigid-like wet modes
    # exact step of eta'' + 2 zeta w eta' + w^2 eta = p0 + (p1 - p0) s / h
    Phi = np.zeros((omega.size, 2, 2))
    G0 = np.zeros((omega.size, 2))
    G1 = np.zeros((omega.size, 2))
    for k in range(omega.size):
        A = np.zeros((4, 4))
        A[0, 1], A[1, 0], A[1, 1], A[1, 2], A[2, 3] = 1, -omega[k] ** 2, -2 * zeta[k] * omega[k], 1, 1
        E = sla.expm(A * dt)
        Phi[k], G0[k], G1[k] = E[:2, :2], E[:2, 2] - E[:2, 3] / dt, E[:2, 3] / dt
    # waves: regular head wave, half-cosine ramp over 3 periods
    w = case.wave_frequency(lol)
    T = 2 * math.pi / w
    om = ds["omega"].values
    X = ds["excitation_force"].sel(influenced_dof=dofs).isel(wave_direction=0).values
    Xw = np.array([np.interp(w, om, X[:, i].real) + 1j * np.interp(w, om, X[:, i].imag)
                   for i in range(len(dofs))]) * case.wave_amplitude
    # radiation memory: weights of the held intervals, the IRF at the database's step
    t_irf = ds["time"].values
    K = ds["irf"].transpose("time", "influenced_dof", "radiating_dof").sel(**sel).values
    h_irf = t_irf[1] - t_irf[0]
    if abs(dt - h_irf) > 1e-12 or memory > t_irf[-1] + 1e-9:
        raise SystemExit(f"the plain script takes dt = the IRF step {h_irf} s and memory "
                         f"<= {t_irf[-1]} s")
    n_mem = int(round(memory / dt))
    Wk = 0.5 * dt * (K[1:n_mem + 1] + K[:n_mem])           # (n_mem, n, n)
    j = case.midship_section
    xs = case.x_sections[j]
    Mrow = EI * _modes(np.array([xs - x0]), L, x_g - x0, roots, 2)[:, 0]
    return dict(psi=psi, Phi=Phi, G0=G0, G1=G1, w=w, ramp=3 * T, Xw=Xw, Wk=Wk, Mrow=Mrow,
                dt=dt, n=len(dofs))


def run_plain(n_steps, **kw):
    """(seconds of the loop, midship VBM at t_0 ... t_N)."""
    s = setup(**kw)
    psi, Phi, G0, G1, dt = s["psi"], s["Phi"], s["G0"], s["G1"], s["dt"]
    Xw, w, Tr, Wk, Mrow, n = s["Xw"], s["w"], s["ramp"], s["Wk"], s["Mrow"], s["n"]
    hist = np.zeros((Wk.shape[0], n))                      # held velocities, newest first
    eta, etad = np.zeros(n), np.zeros(n)
    F_prev = np.zeros(n)                                   # F at t = 0 (calm, at rest)
    v_n = v_nm1 = np.zeros(n)
    M = np.empty(n_steps + 1)
    M[0] = 0.0
    t0 = time.perf_counter()
    for k in range(n_steps):
        t1 = (k + 1) * dt
        vbar = v_n if k == 0 else 1.5 * v_n - 0.5 * v_nm1  # step mean, linear extrapolation
        hist[1:] = hist[:-1]
        hist[0] = vbar
        F_mem = -np.einsum("kij,kj->i", Wk, hist)
        r = 0.5 * (1 - math.cos(math.pi * min(t1 / Tr, 1.0)))
        F_new = r * np.real(Xw * np.exp(-1j * w * t1)) + F_mem
        p0, p1 = psi.T @ F_prev, psi.T @ F_new
        eta, etad = (Phi[:, 0, 0] * eta + Phi[:, 0, 1] * etad + G0[:, 0] * p0 + G1[:, 0] * p1,
                     Phi[:, 1, 0] * eta + Phi[:, 1, 1] * etad + G0[:, 1] * p0 + G1[:, 1] * p1)
        q = psi @ eta
        v_nm1, v_n = v_n, psi @ etad
        F_prev = F_new
        M[k + 1] = Mrow @ q
    return time.perf_counter() - t0, M


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=10000)
    ap.add_argument("--dt", type=float, default=0.05)
    ap.add_argument("--memory", type=float, default=120.0)
    ap.add_argument("--lol", type=float, default=1.0)
    a = ap.parse_args(argv)
    sec, M = run_plain(a.steps, dt=a.dt, memory=a.memory, lol=a.lol)
    print(f"plain monolithic script: {a.steps} steps in {sec:.3f} s, {a.steps / sec:.0f} steps/s, "
          f"max |M_mid| {np.max(np.abs(M)):.6e} N m")


if __name__ == "__main__":
    main()
