"""WAMIT numeric output files: read (import) and write (export), generalised modes included.

Formats (WAMIT User Manual, chapter "Output files", numeric output; one record
per line, blank-separated numbers, no header):

- ``.1`` added mass and damping: ``PER I J Abar_ij Bbar_ij``; PER = 0 is the
  infinite frequency and PER < 0 zero frequency (A only: ``PER I J Abar_ij``);
- ``.3`` (``.3fk``, ``.3sc``) excitation, its Froude-Krylov and scattering
  parts: ``PER BETA I Mod(Xbar_i) Pha(Xbar_i) Re(Xbar_i) Im(Xbar_i)``, BETA and
  the phase in degrees (``.2``, the Haskind excitation, is read when there is no
  ``.3``);
- ``.hst`` hydrostatic restoring: ``I J Cbar_ij``.

PER is the wave period (s), I, J mode indices: 1-6 the rigid modes (surge,
sway, heave, roll, pitch, yaw; rotations about the origin), 7+ generalised
modes.  Nondimensional with the density rho, gravity g and length ULEN = L:

    Abar = A / (rho L^k),  Bbar = B / (rho omega L^k),  Xbar = X / (rho g A L^m),
    Cbar = C / (rho g L^n),

k = 3, 4, 5 for translation-translation, translation-rotation, rotation-rotation
pairs, m = 2 (translation) or 3 (rotation), n = 2, 3, 4 likewise; generalised
modes count as translations (their displacement is a length; with ULEN = 1,
what WEC-Sim and HydroDyn expect, the exponents do not matter).  WAMIT's time
dependence is exp(+i omega t) (X means Re{X e^{i omega t}}) and its phases are
referenced to the origin: X_ours = conj(X_wamit) exp(-i k (x_mid - x_origin) cos beta).

Import: ``import_wamit(prefix, case, basis_csv)``; export: ``export_wamit(ds, prefix)``
(origin at midship on the waterline, x towards the bow; heave -> mode 3, pitch ->
mode 5, every other dof -> 7, 8, ...).  Values are written with ``%.8E`` (9
significant digits), periods with 15 digits.
"""
from __future__ import annotations

import json
import logging
import math
from pathlib import Path

import numpy as np

from .assemble import assemble_database
from .basis import InteropError, import_basis
from .dofs import RIGID_MODES, VERTICAL, database_modes, dof_map, rigid_field

LOG = logging.getLogger(__name__)

EXCITATION_FILES = {".3": "excitation", ".3fk": "froude_krylov", ".3sc": "diffraction"}
VALUE_FMT = "{:.8E}"
PERIOD_FMT = "{:.14E}"


def _translation(i: int) -> bool:
    return not 4 <= i <= 6


def exponent_ab(i: int, j: int) -> int:
    """k of Abar, Bbar: 3 (trans-trans), 4 (mixed), 5 (rot-rot); modes 7+ as translations."""
    return 3 + (not _translation(i)) + (not _translation(j))


def exponent_x(i: int) -> int:
    return 2 if _translation(i) else 3


def exponent_c(i: int, j: int) -> int:
    return exponent_ab(i, j) - 1


def _numbers(path: Path, counts, what: str):
    """(line number, floats) of every non-blank line, each with one of ``counts`` numbers."""
    try:
        text = path.read_text(errors="strict")
    except UnicodeDecodeError:
        raise InteropError(f"WAMIT file {path.name} is not text") from None
    for ln, line in enumerate(text.splitlines(), start=1):
        parts = line.split()
        if not parts:
            continue
        try:
            vals = [float(p) for p in parts]
        except ValueError:
            raise InteropError(f"WAMIT file {path.name} line {ln}: {line.strip()[:60]!r} is not "
                               f"'{what}' (numbers)") from None
        if len(vals) not in counts or not all(math.isfinite(v) for v in vals):
            raise InteropError(f"WAMIT file {path.name} line {ln}: {len(vals)} value(s); expected "
                               f"'{what}' ({' or '.join(map(str, counts))} finite numbers)")
        yield ln, vals


def _mode(v: float, path: Path, ln: int) -> int:
    if v != int(v) or v < 1:
        raise InteropError(f"WAMIT file {path.name} line {ln}: mode index {v:g} must be an "
                           f"integer >= 1")
    return int(v)


def _put(table: dict, key, value, lines: dict, path: Path, ln: int, what: str) -> None:
    """table[key] = value, refusing a second entry with another value (a duplicate line:
    which one is right cannot be told)."""
    if key in table and table[key] != value:
        raise InteropError(f"WAMIT file {path.name} line {ln}: a second entry for {what} "
                           f"(first at line {lines[key]}) with other values; allowed: one "
                           f"entry per {what.split(' ')[0]} (remove the duplicate)")
    table[key] = value
    lines.setdefault(key, ln)


def read_1(path) -> tuple[dict, dict]:
    """``.1`` -> ({period: {(i, j): (Abar, Bbar)}}, {(i, j): Abar at PER = 0}).

    A second line for the same period and pair with other values is refused
    (an identical repeat is accepted)."""
    path = Path(path)
    finite, inf, seen = {}, {}, {}
    for ln, v in _numbers(path, (4, 5), "PER I J A [B]"):
        per, i, j = v[0], _mode(v[1], path, ln), _mode(v[2], path, ln)
        if per == 0:
            _put(inf, (i, j), v[3], seen, path, ln,
                 f"pair I J = {i} {j} at PER = 0 (infinite frequency)")
        elif per > 0:
            if len(v) != 5:
                raise InteropError(f"WAMIT file {path.name} line {ln}: period {per:g} s needs "
                                   f"'PER I J A B' (5 numbers)")
            _put(finite.setdefault(per, {}), (i, j), (v[3], v[4]),
                 seen.setdefault(per, {}), path, ln, f"pair I J = {i} {j} at period {per:g} s")
    if not finite:
        raise InteropError(f"WAMIT file {path.name} has no finite period (PER > 0)")
    return finite, inf


def read_3(path) -> dict:
    """``.3``-type -> {(period, beta_deg): {i: Re + i Im (nondimensional, WAMIT phase)}}."""
    path = Path(path)
    out, seen = {}, {}
    for ln, v in _numbers(path, (7,), "PER BETA I Mod Pha Re Im"):
        i = _mode(v[2], path, ln)
        _put(out.setdefault((v[0], v[1]), {}), i, complex(v[5], v[6]),
             seen.setdefault((v[0], v[1]), {}), path, ln,
             f"mode {i} at period {v[0]:g} s, heading {v[1]:g} deg")
    if not out:
        raise InteropError(f"WAMIT file {path.name} is empty")
    return out


def read_hst(path) -> dict:
    """``.hst`` -> {(i, j): Cbar}."""
    path = Path(path)
    out, seen = {}, {}
    for ln, v in _numbers(path, (3,), "I J C"):
        i, j = _mode(v[0], path, ln), _mode(v[1], path, ln)
        _put(out, (i, j), v[2], seen, path, ln, f"pair I J = {i} {j}")
    return out


def _kept_modes(finite: dict, name: str) -> list[int]:
    modes = sorted({i for d in finite.values() for (i, j) in d if i == j})
    if not modes:
        raise InteropError(f"WAMIT file {name} has no diagonal entry (I = J)")
    dropped = [m for m in modes if m <= 6 and RIGID_MODES[m] not in VERTICAL]
    if dropped:
        LOG.warning("%s: rigid modes %s (%s) dropped: not vertical fields phi(x) (kept: heave, "
                    "pitch, generalised modes)", name, ", ".join(map(str, dropped)),
                    ", ".join(RIGID_MODES[m] for m in dropped))
    kept = [m for m in modes if m not in dropped]
    if not kept:
        raise InteropError(f"WAMIT file {name}: no mode left after dropping surge, sway, roll "
                           f"and yaw (modes {', '.join(map(str, modes))})")
    return kept


def _radiation(finite, modes, rho, ulen, name):
    periods = sorted(finite, reverse=True)              # increasing frequency
    omega = np.array([2 * math.pi / p for p in periods])
    n = len(modes)
    A, B = np.zeros((len(periods), n, n)), np.zeros((len(periods), n, n))
    for a, per in enumerate(periods):
        d = finite[per]
        for m in modes:
            if (m, m) not in d:
                raise InteropError(f"WAMIT file {name}: period {per:.6g} s has no entry for "
                                   f"mode {m} (modes of the file: "
                                   f"{', '.join(map(str, modes))})")
        for p, i in enumerate(modes):
            for q, j in enumerate(modes):
                ab = d.get((i, j), (0.0, 0.0))
                s = rho * ulen ** exponent_ab(i, j)
                A[a, p, q], B[a, p, q] = ab[0] * s, ab[1] * s * omega[a]
    return periods, omega, A, B


def _excitation(table, periods, modes, rho, g, ulen, name):
    """(headings (rad), X (n_omega, n_beta, n)) nondimensional WAMIT -> SI, WAMIT phase."""
    per_x = sorted({p for p, _ in table})
    keymap = {}
    for p in per_x:
        near = [q for q in periods if abs(q - p) <= 1e-6 * q]
        if not near:
            raise InteropError(f"WAMIT file {name}: period {p:.6g} s is not in the .1 file")
        keymap[p] = near[0]
    betas = sorted({b for _, b in table})
    X = np.zeros((len(periods), len(betas), len(modes)), complex)
    seen = set()
    for (p, b), d in table.items():
        a, c = periods.index(keymap[p]), betas.index(b)
        seen.add((a, c))
        for k, m in enumerate(modes):
            if m not in d:
                raise InteropError(f"WAMIT file {name}: no excitation for mode {m} at period "
                                   f"{p:.6g} s, heading {b:g} deg (modes of the .1 file: "
                                   f"{', '.join(map(str, modes))})")
            X[a, c, k] = d[m] * rho * g * ulen ** exponent_x(m)
    for a, per in enumerate(periods):
        for c, b in enumerate(betas):
            if (a, c) not in seen:
                raise InteropError(f"WAMIT file {name}: no excitation at period {per:.6g} s, "
                                   f"heading {b:g} deg (the .1 file has that period)")
    return np.radians(betas), X


def _matrix(d: dict, modes, scale) -> np.ndarray:
    return np.array([[d.get((i, j), 0.0) * scale(i, j) for j in modes] for i in modes])


def _source_files(prefix: Path) -> dict:
    files = {s: prefix.with_name(prefix.name + s) for s in (".1", ".3", ".hst", ".3fk", ".3sc")}
    haskind = prefix.with_name(prefix.name + ".2")
    if not files[".3"].is_file() and haskind.is_file():
        LOG.info("no %s: the Haskind excitation %s is used", files[".3"].name, haskind.name)
        files[".3"] = haskind
    for s in (".1", ".3"):
        if not files[s].is_file():
            raise FileNotFoundError(f"WAMIT file {str(files[s])!r} does not exist (an import "
                                    f"needs PREFIX.1 and PREFIX.3 or PREFIX.2; PREFIX.hst, "
                                    f".3fk, .3sc are optional)")
    return {s: p for s, p in files.items() if p.is_file()}


def _source(files: dict, case, ulen: float) -> dict:
    """The WAMIT files in SI units, WAMIT's modes and phases: ``modes``, ``omega``, ``A``,
    ``B``, ``ex`` {kind: (headings, X)}, ``C`` and ``A_inf`` (None when absent)."""
    finite, inf = read_1(files[".1"])
    modes = _kept_modes(finite, files[".1"].name)
    periods, omega, A, B = _radiation(finite, modes, case.rho, ulen, files[".1"].name)
    ex = {}
    for s, key in EXCITATION_FILES.items():
        if s in files:
            ex[key] = _excitation(read_3(files[s]), periods, modes, case.rho, case.g, ulen,
                                  files[s].name)
    C = None
    if ".hst" in files:
        hst = read_hst(files[".hst"])
        missing = [m for m in modes if (m, m) not in hst]
        if missing:
            raise InteropError(f"WAMIT file {files['.hst'].name} has no diagonal entry "
                               f"(I = J) for mode(s) {', '.join(map(str, missing))} (modes "
                               f"of the .1 file: {', '.join(map(str, modes))}); a missing "
                               f"restoring is not zero: give every diagonal entry")
        rg = case.rho * case.g
        C = _matrix(hst, modes, lambda i, j: rg * ulen ** exponent_c(i, j))
    A_inf = None
    if all((m, m) in inf for m in modes):
        A_inf = _matrix(inf, modes, lambda i, j: case.rho * ulen ** exponent_ab(i, j))
    else:
        LOG.warning("%s has no infinite-frequency entries (PER = 0) for every mode",
                    files[".1"].name)
    return dict(modes=modes, omega=omega, A=A, B=B, ex=ex, C=C, A_inf=A_inf)


def import_wamit(prefix, case, basis_csv, *, origin_x: float | None = None,
                 ulen: float = 1.0):
    """Import WAMIT output into our database layout (see the module docstring).

    Parameters
    ----------
    prefix : path
        ``PREFIX.1`` and ``PREFIX.3`` are read, ``PREFIX.hst``, ``.3fk``,
        ``.3sc`` when present.
    case : hydroelastic.case.Case or str
        Gives rho, g, depth, the beam, midship and the IRF settings.
    basis_csv : path
        One column per kept mode, in increasing mode order (heave, pitch,
        generalised modes); surge, sway, roll and yaw are dropped.
    origin_x : float, optional
        x (m, case frame) of the WAMIT origin (phase reference, rotation centre
        of pitch); default midship, case.length / 2.
    ulen : float
        WAMIT's ULEN (m).
    """
    from ..case import resolve
    case = resolve(case)
    if not (math.isfinite(ulen) and ulen > 0):
        raise InteropError(f"ULEN = {ulen!r}; allowed: a finite length > 0 (m)")
    x_mid = case.length / 2
    x_o = x_mid if origin_x is None else float(origin_x)
    if not math.isfinite(x_o):
        raise InteropError(f"origin x = {origin_x!r}; allowed: a finite x (m, case frame)")
    files = _source_files(Path(prefix))
    src = _source(files, case, ulen)
    modes, omega, ex = src["modes"], src["omega"], src["ex"]
    headings = ex["excitation"][0]
    basis, binfo = import_basis(case, basis_csv)
    xs = np.linspace(case.x_aft, case.x_fore, 257)
    labels = [f"mode {m} ({RIGID_MODES.get(m, 'generalised')})" for m in modes]
    rigid = {k: rigid_field(RIGID_MODES[m], xs, x_o) for k, m in enumerate(modes) if m <= 6}
    dmap = dof_map(labels, rigid, xs, basis(xs), f"basis CSV {Path(basis_csv).name}")
    k = np.array([_wavenumber(case, w) for w in omega])
    shift = np.exp(-1j * np.outer(k * (x_mid - x_o), np.cos(headings)))[:, :, None]
    conv = {key: dmap.to_ours_vector(np.conj(X) * shift) for key, (_, X) in ex.items()}
    blob = b"".join(files[s].read_bytes() for s in sorted(files)) + Path(basis_csv).read_bytes()
    blob += json.dumps({"format": "wamit", "origin_x": x_o, "ulen": ulen}).encode()
    attrs = {"import_format": "WAMIT", "import_source": str(Path(prefix)),
             "import_files": ",".join(p.name for p in files.values()),
             "import_modes": ",".join(map(str, modes)), "import_origin_x": x_o,
             "import_ulen": float(ulen), "mesh_source": f"WAMIT {Path(prefix).name}", **binfo}
    return assemble_database(
        case, basis, omega=omega, headings=headings, added_mass=dmap.to_ours(src["A"]),
        damping=dmap.to_ours(src["B"]), excitation=conv["excitation"],
        froude_krylov=conv.get("froude_krylov"), diffraction=conv.get("diffraction"),
        added_mass_inf=None if src["A_inf"] is None else dmap.to_ours(src["A_inf"]),
        hydrostatics=None if src["C"] is None else dmap.to_ours(src["C"]), attrs=attrs,
        key_blob=blob)


def _wavenumber(case, omega):
    from ..dispersion import wavenumber
    return wavenumber(float(omega), case.g, case.depth)


def database_in_modes(ds, rigid_only: bool = False) -> dict:
    """A database's coefficients in WAMIT modes (SI, exp(-i omega t), phase at the origin =
    midship): keys ``modes``, ``names``, ``omega``, ``headings``, ``A``, ``B``, ``A_inf``,
    ``C``, ``X`` (and ``FK``, ``SC`` when stored), ``map`` (the full :class:`DofMap`)."""
    modes, dmap = database_modes(ds)
    keep = [k for k, m in enumerate(modes) if m <= 6 or not rigid_only]
    if not keep:
        raise InteropError("the database has no heave or pitch dof: nothing for a rigid-body "
                           "export")
    names = [str(n) for n in ds["radiating_dof"].values]
    pair = dict(influenced_dof=names, radiating_dof=names)
    T = dmap.T[keep]

    def mat(v, *lead):
        return T @ ds[v].transpose(*lead, "influenced_dof", "radiating_dof").sel(
            **pair).values @ T.T

    def vec(v):
        X = ds[v].transpose("omega", "wave_direction", "influenced_dof").sel(
            influenced_dof=names).values
        return X @ T.T
    out = dict(modes=[modes[k] for k in keep], names=[names[k] for k in keep], map=dmap,
               omega=ds["omega"].values, headings=np.atleast_1d(ds["wave_direction"].values),
               A=mat("added_mass", "omega"), B=mat("radiation_damping", "omega"),
               A_inf=mat("added_mass_inf"), C=mat("hydrostatic_stiffness"),
               X=vec("excitation_force"))
    for key, v in (("FK", "Froude_Krylov_force"), ("SC", "diffraction_force")):
        if v in ds:
            out[key] = vec(v)
    return out


def export_wamit(ds, prefix, *, ulen: float = 1.0, rigid_only: bool = False) -> dict:
    """Write ``PREFIX.1``, ``.3`` (``.3fk``, ``.3sc`` when stored) and ``.hst``.

    ``rigid_only``: heave and pitch only (modes 3 and 5, what HydroDyn reads).
    Returns {"files": [paths], "modes": {mode: dof name}}.
    """
    if not (math.isfinite(ulen) and ulen > 0):
        raise InteropError(f"ULEN = {ulen!r}; allowed: a finite length > 0 (m)")
    prefix = Path(prefix)
    prefix.parent.mkdir(parents=True, exist_ok=True)
    d = database_in_modes(ds, rigid_only)
    rho, g = float(ds.attrs["rho"]), float(ds.attrs["g"])
    modes, f = d["modes"], VALUE_FMT
    lines = []
    for p, i in enumerate(modes):
        for q, j in enumerate(modes):
            a = d["A_inf"][p, q] / (rho * ulen ** exponent_ab(i, j))
            lines.append(f"{PERIOD_FMT.format(0.0)} {i:5d} {j:5d} {f.format(a)}")
    for a in np.argsort(-d["omega"]):                   # increasing period, as WAMIT
        w = d["omega"][a]
        per = PERIOD_FMT.format(2 * math.pi / w)
        for p, i in enumerate(modes):
            for q, j in enumerate(modes):
                s = rho * ulen ** exponent_ab(i, j)
                lines.append(f"{per} {i:5d} {j:5d} {f.format(d['A'][a, p, q] / s)} "
                             f"{f.format(d['B'][a, p, q] / (s * w))}")
    written = [_write(prefix.with_name(prefix.name + ".1"), lines)]
    for s, key in ((".3", "X"), (".3fk", "FK"), (".3sc", "SC")):
        if key in d:
            written.append(_write_3(prefix.with_name(prefix.name + s), d, d[key], rho * g,
                                    ulen))
    lines = [f"{i:5d} {j:5d} {f.format(d['C'][p, q] / (rho * g * ulen ** exponent_c(i, j)))}"
             for p, i in enumerate(modes) for q, j in enumerate(modes)]
    written.append(_write(prefix.with_name(prefix.name + ".hst"), lines))
    LOG.info("WAMIT files %s.{1,3,hst}: modes %s", prefix, ", ".join(
        f"{m} {n}" for m, n in zip(modes, d["names"])))
    return {"files": written, "modes": dict(zip(modes, d["names"]))}


def _write_3(path, d, X, rg, ulen):
    f, lines = VALUE_FMT, []
    for a in np.argsort(-d["omega"]):
        per = PERIOD_FMT.format(2 * math.pi / d["omega"][a])
        for c, beta in enumerate(d["headings"]):
            for p, i in enumerate(d["modes"]):
                xw = np.conj(X[a, c, p]) / (rg * ulen ** exponent_x(i))
                lines.append(f"{per} {np.degrees(beta):.10f} {i:5d} {f.format(abs(xw))} "
                             f"{np.degrees(np.angle(xw)):.6f} {f.format(xw.real)} "
                             f"{f.format(xw.imag)}")
    return _write(path, lines)


def _write(path: Path, lines) -> Path:
    tmp = path.with_name(f".{path.name}.partial")
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(path)
    return path
