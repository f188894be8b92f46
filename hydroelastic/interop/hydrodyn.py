"""OpenFAST HydroDyn: the radiation state space (``.ss``) and the WAMIT files it reads.

HydroDyn (``PotMod = 1``, ``RdtnMod = 2``, ``PotFile = ROOT``) reads ``ROOT.1``,
``ROOT.3``, ``ROOT.hst`` (WAMIT format, 6 rigid dofs per body: HydroDyn has no
generalised modes, so only heave and pitch are written, as modes 3 and 5) and the
radiation state space ``ROOT.ss`` in the format SS_Fitting writes and
``SS_Radiation.f90`` reads (one record per line, blank-separated)::

    <title line>
    1 1 1 1 1 1         %Enabled DoFs           (6 flags per body)
    N                   %Radiation states
    0 0 r 0 r 0         %Radiation states per DoF (sum = N; states of input dof j)
    A  (N lines of N)
    B  (N lines of 6)
    C  (6 lines of N)

x' = A x + B qdot, y = C x, and HydroDyn *adds* y to the platform force
(``WAMIT_CalcOutput``: F = ... + F_Rdtn, F_Rdtn = y): y is the memory force
itself, C exp(A t) B = -K(t).  Units SI (dimensional, as SS_Fitting writes
them), dofs surge ... yaw about the WAMIT origin (midship on the waterline here).

Our realisation is one MIMO system K(t) ~ C exp(A t) B (docs/hydro.md);
HydroDyn cuts its matrices by ``states per DoF`` when a dof is disabled, so the
file holds one copy of (A, B[:, j], -C) per rigid input dof j (block diagonal,
N = 2 r for heave and pitch): its impulse response is exactly ours.  All six
dofs are flagged enabled (the rigid modes we lack have zero B and C).
"""
from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
from scipy.linalg import block_diag

from .basis import InteropError
from .dofs import database_modes
from .wamit import export_wamit

LOG = logging.getLogger(__name__)

SS_FMT = "%.10E"


def rigid_state_space(ds):
    """(A, B (N, 6), C (6, N), states per dof (6,)) in HydroDyn's convention (module docstring)."""
    from ..hydrodynamics.state_space import ensure_state_space, realisation_from_database
    if "ss_A" not in ds:
        LOG.info("the database has no state-space realisation: computing it")
        ensure_state_space(ds)
    real = realisation_from_database(ds)
    all_modes, dmap = database_modes(ds)
    keep = [k for k, m in enumerate(all_modes) if m <= 6]
    if not keep:
        raise InteropError("the database has no heave or pitch dof: nothing for HydroDyn")
    modes, T = [all_modes[k] for k in keep], dmap.T[keep]
    Bs, Cs = real.B @ T.T, T @ real.C                  # (r, n_rigid), (n_rigid, r)
    r = real.order
    blocks_B, blocks_C, spdof = [], [], np.zeros(6, dtype=int)
    for b, m in enumerate(modes):
        Bj = np.zeros((r, 6))
        Bj[:, m - 1] = Bs[:, b]
        Cj = np.zeros((6, r))
        Cj[[mm - 1 for mm in modes], :] = -Cs
        blocks_B.append(Bj)
        blocks_C.append(Cj)
        spdof[m - 1] = r
    A = block_diag(*[real.A] * len(modes))
    return A, np.vstack(blocks_B), np.hstack(blocks_C), spdof


def write_ss(path, A, B, C, spdof, title: str) -> Path:
    """Write a HydroDyn ``.ss`` file (format in the module docstring)."""
    path = Path(path)
    n = A.shape[0]
    if B.shape != (n, 6) or C.shape != (6, n) or int(np.sum(spdof)) != n:
        raise InteropError(f"state space: A {A.shape}, B {B.shape}, C {C.shape}, states per "
                           f"dof {list(spdof)}: inconsistent")
    tmp = path.with_name(f".{path.name}.partial")
    with tmp.open("w") as fh:
        fh.write(title.replace("\n", " ") + "\n")
        fh.write("1 1 1 1 1 1    %Enabled DoFs\n")
        fh.write(f"{n}    %Radiation states\n")
        fh.write(" ".join(str(int(s)) for s in spdof) + "    %Radiation states per DOFs\n")
        for M in (A, B, C):
            np.savetxt(fh, M, fmt=SS_FMT)
    tmp.replace(path)
    return path


def read_ss(path) -> dict:
    """Read a HydroDyn ``.ss`` file: {title, enabled (6,), spdof (6,), A, B, C}.

    The checks of ``SS_Radiation.f90``: the number of states equals the sum of the
    states per dof and the number of matrix lines 2 N + 6.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"HydroDyn state-space file {str(path)!r} does not exist")
    lines = path.read_text().splitlines()
    name = path.name

    def ints(k, what):
        try:
            return [int(v) for v in lines[k].split("%")[0].split()]
        except (ValueError, IndexError):
            raise InteropError(f"{name} line {k + 1}: expected {what} (integers)") from None
    enabled, (n,), spdof = ints(1, "6 enabled-dof flags"), ints(2, "the number of states"), \
        ints(3, "6 numbers of states per dof")
    body = [ln for ln in lines[4:] if ln.strip()]
    if len(enabled) != 6 or len(spdof) != 6 or sum(spdof) != n or len(body) != 2 * n + 6:
        raise InteropError(f"{name}: {n} states, states per dof {spdof} (sum {sum(spdof)}), "
                           f"{len(body)} matrix lines; expected sum = N and 2 N + 6 lines")
    try:
        rows = [np.array(ln.split(), dtype=float) for ln in body]
    except ValueError:
        raise InteropError(f"{name}: a matrix line is not numbers") from None
    A, B, C = (np.vstack(rows[:n]), np.vstack(rows[n:2 * n]), np.vstack(rows[2 * n:]))
    if A.shape != (n, n) or B.shape != (n, 6) or C.shape != (6, n):
        raise InteropError(f"{name}: A {A.shape}, B {B.shape}, C {C.shape}; expected "
                           f"({n}, {n}), ({n}, 6), (6, {n})")
    return dict(title=lines[0], enabled=np.array(enabled), spdof=np.array(spdof), A=A, B=B,
                C=C)


def impulse_response(ss: dict, t) -> np.ndarray:
    """C exp(A t) B of a ``.ss`` (n_t, 6, 6): -K(t) in HydroDyn's sign."""
    lam, V = np.linalg.eig(ss["A"])
    Bm, Cm = np.linalg.solve(V, ss["B"]), ss["C"] @ V
    E = np.exp(np.outer(np.asarray(t, float), lam))
    return np.einsum("ik,tk,kj->tij", Cm, E, Bm).real


def export_hydrodyn(ds, root) -> dict:
    """Write ``ROOT.1``, ``ROOT.3``, ``ROOT.hst`` (heave and pitch) and ``ROOT.ss``.

    Returns {"files": [paths], "modes": {mode: dof name}, "states": N}.
    """
    root = Path(root)
    w = export_wamit(ds, root, rigid_only=True)
    A, B, C, spdof = rigid_state_space(ds)
    title = (f"hydroelastic: radiation state space of {ds.attrs.get('case_name')} "
             f"({ds.attrs.get('basis_kind')} basis, dofs {', '.join(w['modes'].values())}); "
             f"SI, origin x = {float(ds.attrs['phase_reference_x']):g} m, y = C x = memory "
             f"force")
    ss = write_ss(root.with_name(root.name + ".ss"), A, B, C, spdof, title)
    LOG.info("HydroDyn files %s.{1,3,hst,ss}: %d states", root, A.shape[0])
    return {"files": w["files"] + [ss], "modes": w["modes"], "states": int(A.shape[0])}
