"""The reference "plain monolithic script" of the FE model (the paper's TD method).

What an engineer would write without FMI, sharing no code with the FMU runtime
(``fmus/``): textbook Hermite-cubic beam elements of the uniform barge (consistent
mass, bending stiffness, elastic foundation k_f = rho g B), the infinite-frequency
added mass of the stations database on the w-dofs, Rayleigh damping C = a0 M_el +
a1 K on the elastic motion with a0, a1 giving the first two elastic wet modes the
case's ratio, Newmark average acceleration with the acceleration made consistent
with the load at the start of every step, the radiation memory as a convolution of
the stations IRF with the velocity history, and the midship bending moment by
equilibrium of the free body aft of the section (nodal loads spread as hat
functions).  The coupling is the co-simulation default's, explicitly (see
:mod:`benchmarks.plain`).

    python benchmarks/plain_fe.py [--steps N] [--dt DT] [--memory T] [--lol L]
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
import scipy.linalg as sla

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def _hermite(t, h):
    return np.array([1 - 3 * t**2 + 2 * t**3, h * (t - 2 * t**2 + t**3),
                     3 * t**2 - 2 * t**3, h * (-t**2 + t**3)])


def setup(case_name="paper_barge", dt=0.05, memory=120.0, lol=1.0):
    from hydroelastic.case import resolve
    from hydroelastic.hydrodynamics.database import load_database
    case = resolve(case_name)
    ds = load_database(case, "stations", build=False)
    ne = case.n_elements
    x = np.linspace(case.x_aft, case.x_fore, ne + 1)
    h = x[1] - x[0]
    nn, nd = ne + 1, 2 * (ne + 1)
    m = case.rho * case.breadth * case.draft
    EI, kf = float(case.bending_stiffness), case.rho * case.g * case.breadth
    Me = h / 420 * np.array([[156, 22 * h, 54, -13 * h], [22 * h, 4 * h * h, 13 * h, -3 * h * h],
                             [54, 13 * h, 156, -22 * h], [-13 * h, -3 * h * h, -22 * h, 4 * h * h]])
    Ke = EI / h**3 * np.array([[12, 6 * h, -12, 6 * h], [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                               [-12, -6 * h, 12, -6 * h], [6 * h, 2 * h * h, -6 * h, 4 * h * h]])
    M, K, Kf = np.zeros((nd, nd)), np.zeros((nd, nd)), np.zeros((nd, nd))
    for e in range(ne):
        s = slice(2 * e, 2 * e + 4)
        M[s, s] += m * Me
        K[s, s] += Ke
        Kf[s, s] += kf * Me
    w = np.arange(0, nd, 2)                                 # the w-dofs (stations)
    dofs = [str(d) for d in ds["radiating_dof"].values]
    sel = dict(influenced_dof=dofs, radiating_dof=dofs)
    A_inf = ds["added_mass_inf"].sel(**sel).values
    Mt = M.copy()
    Mt[np.ix_(w, w)] += A_inf
    Kt = K + Kf
    # elastic part of the mass: M minus its rigid-body (heave, pitch about x_G) part
    x_g = 0.5 * (case.x_aft + case.x_fore)
    R = np.zeros((nd, 2))
    R[0::2, 0], R[0::2, 1], R[1::2, 1] = 1.0, x - x_g, 1.0
    P_el = np.eye(nd) - R @ np.linalg.solve(R.T @ M @ R, (M @ R).T)
    M_el = M @ P_el
    M_el = 0.5 * (M_el + M_el.T)
    lam, psi = sla.eigh(Kt, Mt)
    omega = np.sqrt(np.maximum(lam, 0.0))
    share = np.einsum("ij,ij->j", psi, (M - M_el) @ psi)
    rigid = set(np.argsort(-share)[:2])
    el = [j for j in range(nd) if j not in rigid][:2]
    A = np.array([[psi[:, j] @ M_el @ psi[:, j], psi[:, j] @ K @ psi[:, j]] for j in el])
    a0, a1 = np.linalg.solve(A, 2 * case.damping_ratio * omega[el])
    C = a0 * M_el + a1 * K
    al, de = 0.25, 0.5
    Keff = Mt / (al * dt * dt) + de / (al * dt) * C + Kt
    # midship bending moment: free body aft of the section, loads as hat functions
    j = case.midship_section
    xs = case.x_sections[j]
    G = np.zeros((nn, nn))
    for e in range(ne):
        G[e:e + 2, e:e + 2] += h / 6 * np.array([[2, 1], [1, 2]])
    gx, gw = np.polynomial.legendre.leggauss(8)
    rows_F, rows_d = np.zeros(nn), np.zeros(nd)
    for e in range(ne):
        x0, x1 = x[e], min(x[e + 1], xs)
        if x1 <= x0:
            break
        xq = 0.5 * (x0 + x1) + 0.5 * (x1 - x0) * gx
        wq = 0.5 * (x1 - x0) * gw * (xs - xq)
        t = (xq - x[e]) / h
        rows_F[e] += wq @ (1 - t)                           # hats of the two nodes
        rows_F[e + 1] += wq @ t
        rows_d[2 * e:2 * e + 4] += _hermite(t, h) @ wq
    MF = np.linalg.solve(G, rows_F)                          # (G^-1 F) spread as hats
    Md, Ma = -kf * rows_d, -m * rows_d
    Mv = a0 * Ma @ P_el
    # waves and radiation memory
    om_w = case.wave_frequency(lol)
    om = ds["omega"].values
    X = ds["excitation_force"].sel(influenced_dof=dofs).isel(wave_direction=0).values
    Xw = np.array([np.interp(om_w, om, X[:, i].real) + 1j * np.interp(om_w, om, X[:, i].imag)
                   for i in range(nn)]) * case.wave_amplitude
    K_irf = ds["irf"].transpose("time", "influenced_dof", "radiating_dof").sel(**sel).values
    t_irf = ds["time"].values
    h_irf = t_irf[1] - t_irf[0]
    if abs(dt - h_irf) > 1e-12 or memory > t_irf[-1] + 1e-9:
        raise SystemExit(f"the plain script takes dt = the IRF step {h_irf} s and memory "
                         f"<= {t_irf[-1]} s")
    n_mem = int(round(memory / dt))
    Wk = 0.5 * dt * (K_irf[1:n_mem + 1] + K_irf[:n_mem])
    # LU, not Cholesky: Mt carries the BEM's A_inf, not exactly symmetric (the same M as Keff)
    return dict(Mt=Mt, C=C, Kt=Kt, Mc=sla.lu_factor(Mt), LU=sla.lu_factor(Keff), w=w,
                A_inf=A_inf, MF=MF, Md=Md, Ma=Ma, Mv=Mv, Xw=Xw, om=om_w,
                ramp=3 * 2 * math.pi / om_w, Wk=Wk, dt=dt, nn=nn, nd=nd)


def run_plain_fe(n_steps, **kw):
    """(seconds of the loop, midship VBM at t_0 ... t_N)."""
    s = setup(**kw)
    Mt, C, Kt, Mc, LU, w = s["Mt"], s["C"], s["Kt"], s["Mc"], s["LU"], s["w"]
    A_inf, MF, Md, Ma, Mv = s["A_inf"], s["MF"], s["Md"], s["Ma"], s["Mv"]
    Xw, om, Tr, Wk, dt, nn, nd = s["Xw"], s["om"], s["ramp"], s["Wk"], s["dt"], s["nn"], s["nd"]
    al, de = 0.25, 0.5
    hist = np.zeros((Wk.shape[0], nn))
    d, v, a = np.zeros(nd), np.zeros(nd), np.zeros(nd)
    F_prev = np.zeros(nn)
    v_n = v_nm1 = np.zeros(nn)
    M = np.empty(n_steps + 1)
    M[0] = 0.0
    t0 = time.perf_counter()
    for k in range(n_steps):
        t1 = (k + 1) * dt
        vbar = v_n if k == 0 else 1.5 * v_n - 0.5 * v_nm1
        hist[1:] = hist[:-1]
        hist[0] = vbar
        r = 0.5 * (1 - math.cos(math.pi * min(t1 / Tr, 1.0)))
        F_new = r * np.real(Xw * np.exp(-1j * om * t1)) - np.einsum("kij,kj->i", Wk, hist)
        F0, F1 = np.zeros(nd), np.zeros(nd)
        F0[w], F1[w] = F_prev, F_new
        a = sla.lu_solve(Mc, F0 - C @ v - Kt @ d)            # consistent with the load
        rhs = (F1 + Mt @ (d / (al * dt * dt) + v / (al * dt) + (0.5 / al - 1) * a)
               + C @ (de / (al * dt) * d + (de / al - 1) * v + 0.5 * dt * (de / al - 2) * a))
        d1 = sla.lu_solve(LU, rhs)
        a1 = (d1 - d) / (al * dt * dt) - v / (al * dt) - (0.5 / al - 1) * a
        v = v + dt * ((1 - de) * a + de * a1)
        d, a = d1, a1
        v_nm1, v_n = v_n, v[w]
        F_prev = F_new
        M[k + 1] = MF @ (F_new - A_inf @ a[w]) + Md @ d + Ma @ a + Mv @ v
    return time.perf_counter() - t0, M


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--dt", type=float, default=0.05)
    ap.add_argument("--memory", type=float, default=120.0)
    ap.add_argument("--lol", type=float, default=1.0)
    a = ap.parse_args(argv)
    sec, M = run_plain_fe(a.steps, dt=a.dt, memory=a.memory, lol=a.lol)
    print(f"plain FE script: {a.steps} steps in {sec:.3f} s, {a.steps / sec:.0f} steps/s, "
          f"max |M_mid| {np.max(np.abs(M)):.6e} N m")


if __name__ == "__main__":
    main()
