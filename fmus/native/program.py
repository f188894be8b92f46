"""The native operator file: registers, constants, variables and the two programs.

The file ``resources/native.bin`` of a native FMU is what the generic C runtime
(``runtime.c``) steps; :class:`Program` builds it.  Layout (little-endian,
docs/native-fmus.md "File format"):

======================  ===================================================
``char[8]``             magic ``HENATIV1``
``int64[8]``            nx, nk, n_vars, n_init, n_step, n_strings, n_work, 0
``float64``             h: the communication step size of the operators
``float64[nx]``         the registers' initial values (all mutable state)
``float64[nk]``         the constants (matrices column-major, weights, spectra)
``n_vars x 64 bytes``   variables: int64 vr, type, kind, slot, name; float64
                        baked, lo, hi (sorted by value reference)
``int64[16 n_init]``    the INIT program (run when initialisation ends)
``int64[16 n_step]``    the STEP program (run by every doStep)
``char[n_strings]``     NUL-terminated names (messages)
======================  ===================================================

An operation is 16 int64 words: its code and its operands (register offsets ``x``,
constant offsets ``k``, sizes), listed in :data:`OPS`.
"""
from __future__ import annotations

import math

import numpy as np

MAGIC = b"HENATIV1"
OPW = 16
#: operation codes and their operands (the order of runtime.c's switch)
OPS = {
    "GEMV": (1, "m n A(k) x y acc"),          # y = [y +] A x, A (m, n) column-major
    "COPY": (2, "n src dst"),
    "ADD": (3, "n a b dst"),                   # dst = a + b
    "SUB": (4, "n a b dst"),                   # dst = a - b
    "ADDK": (5, "n k dst"),                    # dst += k
    "NEG": (6, "n src dst"),
    "TIME": (7, "t"),                          # t += h
    "SETTIME": (8, "t"),                       # t = startTime
    "WAVE": (9, "nc m omega(k) phase(k) coef(k) t out ramp(k) rot(k) phasors count K"),  # coef (m, 2 nc)
    "RING": (10, "n C v ring pos count"),
    "CONV": (11, "n C W(k) ring pos out"),
    "CONVB": (12, "n C B N near(k) G(k) ring pos count block far out"),  # G: [Re; Im] (N/2+1, j, i)
    "BAND": (13, "r d0(k) up(k) lo(k) src dst"),
    "CHECKF": (14, "n src name output"),
    "CHECKL": (15, "n src limit"),
    "SPEED": (16, "n v v_mean h_mean x v_end"),  # x += h v, v_end: v extrapolated to the end
}
#: variable kinds and types of the runtime
V_INPUT, V_OUTPUT, V_FIXED, V_TUNABLE, V_CALC = range(5)
T_REAL, T_INT, T_BOOL = range(3)
_VAR = np.dtype([("vr", "<i8"), ("type", "<i8"), ("kind", "<i8"), ("slot", "<i8"),
                 ("name", "<i8"), ("baked", "<f8"), ("lo", "<f8"), ("hi", "<f8")])


class Program:
    """Registers, constants, variables and the INIT / STEP programs of one native FMU."""

    def __init__(self):
        self._x = []          # initial register values, in blocks
        self._nx = 0
        self._k = []
        self._nk = 0
        self.regs = {}        # name -> (offset, size)
        self.ops = {"init": [], "step": []}
        self._strings = bytearray()
        self._string_at = {}
        self.vars = []
        self.n_work = 0

    # --- storage -------------------------------------------------------------
    def reg(self, name: str, value) -> int:
        """A block of registers (its initial values ``value``, or ``value`` zeros)."""
        v = (np.zeros(int(value)) if isinstance(value, (int, np.integer))
             else np.asarray(value, dtype=float).reshape(-1))
        if name in self.regs:
            raise ValueError(f"register block {name!r} twice")
        off = self._nx
        self._x.append(v.copy())
        self._nx += v.size
        self.regs[name] = (off, v.size)
        return off

    def const(self, value, column_major: bool = False) -> int:
        """Constants: a vector, or a matrix (row-major; ``column_major``: as GEMV reads it)."""
        a = np.asarray(value, dtype=float)
        if column_major:
            a = np.asarray(a.T)
        a = np.ascontiguousarray(a).reshape(-1)
        off = self._nk
        self._k.append(a)
        self._nk += a.size
        return off

    def string(self, s: str) -> int:
        if s not in self._string_at:
            self._string_at[s] = len(self._strings)
            self._strings += s.encode() + b"\0"
        return self._string_at[s]

    @property
    def n_constants(self) -> int:
        return self._nk

    @property
    def n_registers(self) -> int:
        return self._nx

    # --- programs ------------------------------------------------------------
    def op(self, section: str, name: str, *args: int) -> None:
        code, spec = OPS[name]
        if len(args) != len(spec.split()):
            raise ValueError(f"operation {name} takes {spec}, got {len(args)} operands")
        self.ops[section].append([code, *map(int, args)])

    def gemv(self, section, A, x: int, y: int, acc: bool = False,
             skip_zeros: bool = False) -> None:
        """y [+]= A x.  ``skip_zeros``: the rows in blocks, each over the columns from its
        first to its last nonzero (:func:`_nonzero_blocks`): the same numbers, since the
        runtime sums each y_i over the columns in order from 0 and the terms left out are
        exact zeros (an output map whose rows read one block of the state)."""
        A = np.asarray(A, dtype=float)
        if x < y + A.shape[0] and y < x + A.shape[1]:
            raise ValueError("GEMV: its input and output registers overlap (the runtime "
                             "reads them as restrict pointers)")
        if not skip_zeros:
            self.op(section, "GEMV", A.shape[0], A.shape[1], self.const(A, column_major=True),
                    x, y, int(acc))
            return
        for r0, r1, c0, c1 in _nonzero_blocks(A):
            if c1 > c0 or not acc:          # an all-zero block still writes y = 0
                self.op(section, "GEMV", r1 - r0, c1 - c0,
                        self.const(A[r0:r1, c0:c1], column_major=True), x + c0, y + r0,
                        int(acc))

    def copy(self, section, n, src, dst):
        self.op(section, "COPY", n, src, dst)

    def check(self, section, n, src, name, output):
        self.op(section, "CHECKF", n, src, self.string(name), int(output))

    def variable(self, vr, vtype, kind, slot=-1, name="", baked=0.0, lo=-np.inf, hi=np.inf):
        self.vars.append((int(vr), int(vtype), int(kind), int(slot), self.string(name),
                          float(baked), float(lo), float(hi)))

    # --- file ----------------------------------------------------------------
    def to_bytes(self, h: float) -> bytes:
        def words(ops):
            a = np.zeros((len(ops), OPW), dtype="<i8")
            for i, o in enumerate(ops):
                a[i, :len(o)] = o
            return a.tobytes()
        x = np.concatenate(self._x) if self._x else np.zeros(0)
        k = np.concatenate(self._k) if self._k else np.zeros(0)
        var = np.array(sorted(self.vars), dtype=_VAR)
        hdr = np.array([x.size, k.size, var.size, len(self.ops["init"]), len(self.ops["step"]),
                        len(self._strings), self.n_work, 0], dtype="<i8")
        return b"".join([MAGIC, hdr.tobytes(), np.array([h], "<f8").tobytes(),
                         x.astype("<f8").tobytes(), k.astype("<f8").tobytes(), var.tobytes(),
                         words(self.ops["init"]), words(self.ops["step"]),
                         bytes(self._strings)])


def _nonzero_blocks(A, overhead: int = 64) -> list:
    """(r0, r1, c0, c1): runs of rows of ``A`` with the same span of columns [c0, c1)
    holding their nonzeros (c0 = c1: all zero), neighbouring runs merged while that
    costs at most ``overhead`` multiply-adds more (one operation's dispatch)."""
    nz = A != 0
    runs = []
    for i in range(A.shape[0]):
        cols = np.flatnonzero(nz[i])
        span = (int(cols[0]), int(cols[-1]) + 1) if cols.size else (0, 0)
        if runs and tuple(runs[-1][2:]) == span:
            runs[-1][1] = i + 1
        else:
            runs.append([i, i + 1, *span])
    blocks = []
    for r0, r1, c0, c1 in runs:
        if blocks:
            b = blocks[-1]
            if c1 == c0:
                m0, m1 = b[2], b[3]
            elif b[3] == b[2]:
                m0, m1 = c0, c1
            else:
                m0, m1 = min(b[2], c0), max(b[3], c1)
            merged = (r1 - b[0]) * (m1 - m0)
            apart = (b[1] - b[0]) * (b[3] - b[2]) + (r1 - r0) * (c1 - c0)
            if merged <= apart + overhead:
                blocks[-1] = [b[0], r1, m0, m1]
                continue
        blocks.append([r0, r1, c0, c1])
    return [tuple(b) for b in blocks]


def read_header(blob: bytes) -> dict:
    """The sizes of an operator file (:meth:`Program.to_bytes`) and its programs' words."""
    if blob[:8] != MAGIC:
        raise ValueError("not a native operator file (magic HENATIV1)")
    hdr = np.frombuffer(blob, "<i8", 8, 8)
    nx, nk, nv, ni, ns, nstr = (int(v) for v in hdr[:6])
    h = float(np.frombuffer(blob, "<f8", 1, 72)[0])
    off = 80 + 8 * nx + 8 * nk + _VAR.itemsize * nv
    init = np.frombuffer(blob, "<i8", OPW * ni, off).reshape(ni, OPW)
    step = np.frombuffer(blob, "<i8", OPW * ns, off + 8 * OPW * ni).reshape(ns, OPW)
    return dict(n_registers=nx, n_constants=nk, n_variables=nv, h=h, init=init, step=step)


def step_operations(blob: bytes) -> float:
    """Floating-point operations of one STEP (a multiply-add counts 2; averaged over a block
    for the blocked convolution; cos + sin of a wave component counted as 40): the
    numerator of the estimated physical limit (operations / the machine's rate)."""
    ops = 0.0
    codes = {v[0]: k for k, v in OPS.items()}
    for o in read_header(blob)["step"]:
        name = codes.get(int(o[0]))
        if name == "GEMV":
            ops += 2.0 * o[1] * o[2]
        elif name == "CONV":
            ops += 2.0 * o[1] * o[2] * o[1]
        elif name == "CONVB":
            n, B, N = int(o[1]), int(o[3]), int(o[4])
            far = 2 * -(-n // 2) * 5 * N * math.log2(N) + 8 * (N // 2 + 1) * n * n
            ops += n * n * (B - 1) + far / B
        elif name == "WAVE":
            ops += o[1] * (40 + 4 * o[2])
        elif name == "BAND":
            ops += 5.0 * o[1]
        elif name in ("ADD", "SUB", "ADDK", "NEG", "CHECKF", "CHECKL"):
            ops += float(o[1])
        elif name == "SPEED":
            ops += 5.0 * o[1]
    return ops
