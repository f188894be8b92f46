"""Lower an initialised Python FMU slave to a native program (:mod:`.program`).

One physics, two evaluators: the slave of the Python FMU (:mod:`fmus.structure.fmu`,
:mod:`fmus.hydro.fmu`) is initialised here, in this process, with the parameters of the
native FMU, exactly as the Python FMU initialises itself; its models then hold every
discrete operator of a step of size h, which this module reads and writes as constants of
a program of the generic runtime:

- StructureModal: the exact Duhamel step ``S`` (2n, 4n) on [eta, eta', p_n, p_n+1]
  (:meth:`~fmus.structure.steppers.DuhamelStepper.matrix`), the load map ``PT`` and the
  fused output operators ``O``, ``OF`` and the constant (``ModalStructure._fused``);
- StructureFEM: the Newmark step, the one linear map [z, z', F_n, F_n+1] -> [z, z', z'']
  in the wet-mode coordinates that the Python model steps with as well
  (:meth:`~fmus.structure.steppers.NewmarkStepper.matrix`, eqs. 12-14), the consistent
  start acceleration (the stepper's on unit loads), and the fused output operators
  (``FEStructure._fused``);
- Hydro: the wave components and the [Re; Im] excitation coefficients of the sum
  (:class:`~fmus.hydro.waves.ExcitationForce`), the IRF weights of the convolution
  (:meth:`~fmus.hydro.radiation.RadiationMemory._fast_weights`: one product, or the
  near weights and the spectrum of the FFT block scheme) or the discrete state-space
  matrices (:meth:`~fmus.hydro.state_space.StateSpaceRadiation.discretise`),
  A_inf, C of the hydro-side variant, and at forward speed B_inf, C_inf of the U-terms
  (the SPEED operation steps their state as :meth:`~fmus.hydro.radiation.HydroModel.advance`).

Nothing of the physics is computed here; the C side multiplies.
"""
from __future__ import annotations

import math

import numpy as np

from .program import (T_BOOL, T_INT, T_REAL, V_CALC, V_FIXED, V_INPUT, V_OUTPUT,
                      V_TUNABLE, Program)


#: the wave phasors are evaluated exactly every WAVE_ANCHOR steps, turned by the step's
#: rotation in between (round-off ~WAVE_ANCHOR ulp: ~3e-14 of the wave force)
WAVE_ANCHOR = 128


class NativeError(ValueError):
    """A configuration the native runtime does not carry (one line, names the thing)."""


def lower_structure(slave, h: float) -> tuple[Program, dict]:
    """The program of an initialised StructureModal / StructureFEM slave for the step h.

    Returns the program and the register of each variable array (name -> offset)."""
    core = slave.core
    fem = slave.kind == "fem"
    d = slave.n
    prog = Program()
    F_in = prog.reg("F", slave.F)
    F_slam = prog.reg("F_slam", slave.F_slam)      # the second interface force, added to F
    F = prog.reg("F_total", slave.F + slave.F_slam)
    prog.op("init", "ADD", d, F_in, F_slam, F)
    balance = bool(slave.start_in_balance) and (
        bool(np.any(slave.q_start != 0)) or (fem and bool(np.any(slave.w_start != 0))))
    interp = int(slave.force_interpolation) == 1
    y0 = core.update_outputs().copy()
    names = ("v", "w", "a", "M", "V", "q")
    cuts = {}
    start = 0
    for k in names:
        cuts[k] = (start, core.views[k].size)
        start += core.views[k].size
    if fem:
        nm = core.newmark
        nd = nm.d.size
        Z = prog.reg("Z", np.concatenate([nm.d, nm.v, slave.F_previous, core._F]))
        a = prog.reg("acc", nm.a)
        tmp = prog.reg("tmp", 3 * nd)
        Fcur = prog.reg("Fcur", core._F)
        F0, F1 = Z + 2 * nd, Z + 2 * nd + d
        S = nm.matrix(h)
        if not balance:
            A0, AF = consistent_acceleration_map(core)
            prog.gemv("init", AF, F, a)
            prog.op("init", "ADDK", nd, prog.const(A0), a)
            prog.copy("init", d, F, Fcur)
            prog.copy("init", d, F, F0)
    else:
        st = core.stepper
        nmod = st.omega.size
        PT, O, _, OF, _, const = core._fused()
        X = prog.reg("X", st._x)
        sn = prog.reg("sn", 2 * nmod)
        Fprev = prog.reg("Fprev", slave.F_previous)
        Fcur = prog.reg("Fcur", core._F)
        if not balance:
            prog.gemv("init", PT, F, X + 3 * nmod)
            prog.copy("init", d, F, Fprev)
            prog.copy("init", d, F, Fcur)
    y = prog.reg("y", y0)
    work = prog.reg("work", y0.size)
    limit = prog.reg("deflection_limit", [slave.deflection_limit])

    def outputs(sec):
        if fem:
            Ox, OFf, _, cst = core._fused()
            # the output rows read blocks of the state (v: v, w: d, M: d, ...): their zero
            # columns skipped, a quarter of the FE step's operations
            prog.gemv(sec, Ox[:, :2 * nd], Z, y, skip_zeros=True)
            prog.gemv(sec, Ox[:, 2 * nd:], a, y, acc=True, skip_zeros=True)
            prog.gemv(sec, OFf, Fcur, work, skip_zeros=True)
            prog.op(sec, "ADD", y0.size, y, work, y)
        else:
            prog.gemv(sec, O, X, y)
            cst = const
            if OF is not None:
                prog.gemv(sec, OF, Fcur, work)
                prog.op(sec, "ADD", y0.size, y, work, y)
        if cst is not None:
            prog.op(sec, "ADDK", y0.size, prog.const(cst), y)
        for k in names:
            off, n = cuts[k]
            prog.check(sec, n, y + off, k, True)

    outputs("init")
    # --- the step
    prog.check("step", d, F_in, "F", False)
    prog.check("step", d, F_slam, "F_slam", False)
    prog.op("step", "ADD", d, F_in, F_slam, F)
    if fem:
        if not interp:
            prog.copy("step", d, F, F0)
        prog.copy("step", d, F, F1)
        prog.gemv("step", S, Z, tmp)
        prog.copy("step", 2 * nd, tmp, Z)
        prog.copy("step", nd, tmp + 2 * nd, a)
        prog.copy("step", d, F, Fcur)
        prog.copy("step", d, F, F0)
    else:
        if interp:
            prog.gemv("step", PT, Fprev, X + 2 * nmod)
            prog.gemv("step", PT, F, X + 3 * nmod)
        else:
            prog.gemv("step", PT, F, X + 2 * nmod)
            prog.copy("step", nmod, X + 2 * nmod, X + 3 * nmod)
        prog.copy("step", d, F, Fcur)
        prog.gemv("step", st.matrix(h), X, sn)
        prog.copy("step", 2 * nmod, sn, X)
        prog.copy("step", d, F, Fprev)
    outputs("step")
    off_w, n_w = cuts["w"]
    prog.op("step", "CHECKL", n_w, y + off_w, limit)
    arrays = {"F": F_in, "F_slam": F_slam, "deflection_limit": limit}
    for k in names:
        arrays[k] = y + cuts[k][0]
    return prog, arrays


def consistent_acceleration_map(core):
    """(a0, A): the FE model's consistent acceleration a = a0 + A F (wet-mode
    coordinates) for its present state and a nodal load F
    (:meth:`~fmus.structure.steppers.NewmarkStepper.consistent_acceleration` on unit
    loads)."""
    nm, nn = core.newmark, core.T.shape[0]
    base = nm.consistent_acceleration(np.zeros(nn))
    cols = [nm.consistent_acceleration(e) - base for e in np.eye(nn)]
    return base, np.array(cols).T


def lower_hydro(slave, h: float) -> tuple[Program, dict]:
    """The program of an initialised Hydro slave for the step h (linear Froude-Krylov)."""
    if slave.fk is not None:
        raise NativeError("froude_krylov = 1 (nonlinear Froude-Krylov on the wetted hull) "
                          "has no native FMU: use the Python FMU (--fmus python)")
    model = slave.model
    n = slave.n
    prog = Program()
    v = prog.reg("v", slave.v)
    w = prog.reg("w", slave.w)
    a = prog.reg("a", slave.a)
    t = prog.reg("t", [model.time])
    y = prog.reg("y", model.y)                 # [F_exc, eta, F_rad, F]
    zeros = prog.reg("zeros", 2 * n)           # F_fk, F_hs: 0 (linear model)
    tmp = prog.reg("tmp", n)
    exc, rad, tot = y, y + n + 1, y + 2 * n + 1
    mem = model.memory
    side = bool(model.hydro_side)
    speed = model.B_inf is not None
    if speed:
        # the U-terms' state (HydroModel.advance): x the integral of the held velocities,
        # v_end the velocity extrapolated to the step's end, the last step mean and its step
        sp_x = prog.reg("speed_x", model._x)
        sp_v = prog.reg("speed_v_end", model._v)
        sp_vm = prog.reg("speed_v_mean", model._v_mean)
        sp_hm = prog.reg("speed_h_mean", [model._h_mean])

    ex = model.excitation
    if ex is not None:
        wv = ex.wave
        nc = wv.omegas.size
        # [Re; Im] of [a X | a] (2 nc, n + 1), laid out (n + 1, 2 nc): one row per output
        wave_k = (prog.const(wv.omegas), prog.const(wv.phases), prog.const(ex._with_eta.T))
        ramp_k = prog.const([wv.ramp_time])
        phasors = prog.reg("phasors", 2 * nc + 1)       # [cos, sin] of the components, t
        # a step turns each phasor by omega_k (h + e) (the constants [cos; sin] of omega_k h,
        # e the clock's round-off, to first order), exactly re-evaluated every
        # WAVE_ANCHOR steps (and on a step of another size)
        rot = prog.const(np.concatenate([np.cos(wv.omegas * h), np.sin(wv.omegas * h)]))
        wave_count = prog.reg("wave_count", 1)

    def wave(sec):
        if ex is None:
            return
        step = sec == "step"
        prog.op(sec, "WAVE", nc, ex._with_eta.shape[1], *wave_k, t, exc, ramp_k,
                rot if step else -1, phasors, wave_count if step else -1, WAVE_ANCHOR)

    def finish(sec, with_side=True):
        if speed and with_side:     # ((F_mem - B_inf v_end) - C_inf x): HydroModel._update
            prog.gemv(sec, model.B_inf, sp_v, tmp)
            prog.op(sec, "SUB", n, rad, tmp, rad)
            prog.gemv(sec, model.C_inf, sp_x, tmp)
            prog.op(sec, "SUB", n, rad, tmp, rad)
        if side and with_side:      # (F_mem - A_inf a) - C w: the order of the Python model
            prog.gemv(sec, model.A_inf, a, tmp)
            prog.op(sec, "SUB", n, rad, tmp, rad)
            prog.gemv(sec, model.C, w, tmp)
            prog.op(sec, "SUB", n, rad, tmp, rad)
        prog.op(sec, "ADD", n, exc, rad, tot)
        for name, off in (("F", tot), ("F_exc", exc), ("F_rad", rad), ("eta", exc + n)):
            prog.check(sec, 1 if name == "eta" else n, off, name, True)

    prog.op("init", "SETTIME", t)
    wave("init")
    finish("init", with_side=False)      # F_rad = 0: no history, w = a = x = v = 0 at the start
    prog.check("step", n, v, "v", False)
    if side:
        prog.check("step", n, w, "w", False)
        prog.check("step", n, a, "a", False)
    if model.radiation == "state_space":
        Phi, Gam = mem.discretise(h)
        r = mem.order
        xs = prog.reg("ss_x", mem.x)
        xn = prog.reg("ss_xn", r)
        g = prog.reg("ss_g", r)
        if isinstance(Phi, tuple):
            d0, up, lo = Phi
            prog.op("step", "BAND", r, prog.const(d0), prog.const(up), prog.const(lo), xs, xn)
        else:
            prog.gemv("step", Phi, xs, xn)
        prog.gemv("step", Gam, v, g)
        prog.op("step", "ADD", r, xn, g, xn)
        prog.copy("step", r, xn, xs)
        prog.gemv("step", mem._minus_C, xs, rad)
    else:
        W, C, B, spectrum = mem._fast_weights(float(h), 1)
        ring = prog.reg("ring", 2 * C * n)
        pos = prog.reg("ring_pos", 1)
        count = prog.reg("count", 1)
        prog.op("step", "RING", n, C, v, ring, pos, count)
        if B:
            # the same sum in blocks, the block length chosen for the C runtime's cost
            # (radix-2 FFTs on N = 2^k >= C + B points): the weights W themselves from
            # the model, the near blocks and the spectrum laid out from them as the model
            # does (RadiationMemory._fast_weights)
            Wt = mem._weights(float(h), C)
            B, N = block_plan(n, C)
            G = np.conjugate(np.fft.rfft(Wt[::-1], n=N, axis=0))
            near = np.ascontiguousarray(Wt[B - 1::-1].transpose(1, 0, 2)).reshape(n, B * n)
            blk = prog.reg("block_start", [-1.0])
            far = prog.reg("far", B * n)
            Gt = G.transpose(0, 2, 1)          # (N/2 + 1, j, i): the runtime's inner loop on i
            Gk = prog.const(np.concatenate([Gt.real.ravel(), Gt.imag.ravel()]))
            prog.op("step", "CONVB", n, C, B, N, prog.const(near, column_major=True), Gk, ring,
                    pos, count, blk, far, rad)
            prog.n_work = 4 * (N // 2 + 1) * n + 4 * N
        else:
            prog.op("step", "CONV", n, C, prog.const(W, column_major=True), ring, pos, rad)
    if speed:
        prog.op("step", "SPEED", n, v, sp_vm, sp_hm, sp_x, sp_v)
    prog.op("step", "TIME", t)
    wave("step")
    finish("step")
    arrays = {"v": v, "w": w, "a": a, "F_exc": exc, "eta": exc + n, "F_rad": rad, "F": tot,
              "F_fk": zeros, "F_hs": zeros + n, "fk_prediction_error": zeros}
    return prog, arrays


def block_plan(n: int, C: int) -> tuple[int, int]:
    """(B, N): the block length of the blocked convolution and its FFT length (a power of
    two >= C + B) with the fewest operations per step for the C runtime: the near part
    n^2 (B - 1) / 2 multiply-adds on average, the far part per block ceil(n / 2) forward and
    as many inverse complex FFTs (5 N log2 N flops each, two real channels per transform)
    and (N / 2 + 1) n^2 complex multiply-adds (4 real each), shared by its B steps."""
    best = None
    for B in (16, 32, 64, 128, 256, 512, 1024):
        if B > C:
            break
        N = 1 << (C + B - 1).bit_length()
        far = 2 * -(-n // 2) * 5 * N * math.log2(N) / 2 + 4 * (N // 2 + 1) * n * n
        cost = n * n * (B - 1) / 2 + far / B
        if best is None or cost < best[0]:
            best = (cost, B, N)
    if best is None:
        return C, 1 << (2 * C - 1).bit_length()
    return best[1], best[2]


def bind_variables(prog: Program, slave, arrays: dict) -> None:
    """The variable table: each FMI variable of the slave to its register or baked value."""
    for vr, var in slave.vars.items():
        name = var.name
        base, _, idx = name.partition("[")
        index = int(idx[:-1]) - 1 if idx else 0
        vtype = {"Real": T_REAL, "Integer": T_INT, "Boolean": T_BOOL}[type(var).__name__]
        caus = var.causality.name
        if caus in ("input", "output"):
            if base not in arrays:
                raise NativeError(f"variable {name}: the native program has no register for it")
            prog.variable(vr, vtype, V_INPUT if caus == "input" else V_OUTPUT,
                          arrays[base] + index, name)
        elif caus == "parameter" and var.variability.name == "tunable":
            prog.variable(vr, vtype, V_TUNABLE, arrays[base] + index, name, lo=0.0, hi=np.inf)
        else:
            kind = V_CALC if caus == "calculatedParameter" else V_FIXED
            prog.variable(vr, vtype, kind, -1, name, float(var.getter()))
