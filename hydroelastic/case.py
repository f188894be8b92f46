"""Case definitions: one small TOML file per ship drives build, run and reference.

A case file describes the hull, the water, the beam (mass and bending
stiffness distributions), the discretisation and the waves.  Built-in cases
live in ``hydroelastic/cases/*.toml``; any other path to a TOML file works the same
way.  Every key is documented in ``docs/cases.md``.

Loading validates every value and raises :class:`CaseError` with a message
that names the key, the value and what is allowed.
"""
from __future__ import annotations

import hashlib
import json
import logging
import math
import tomllib
from dataclasses import dataclass, field, asdict
from pathlib import Path

import numpy as np

from fmus.structure.beam import Table

from .dispersion import frequency_from_wavelength, wavenumber

LOG = logging.getLogger(__name__)

CASES_DIR = Path(__file__).parent / "cases"
DEFAULT_CASE = "paper_barge"
#: the structure models, in the order "both" expands to
STRUCTURES = ("modal", "fem")
#: the interface basis each structure exchanges with the Hydro FMU
BASIS_OF = {"modal": "modal", "fem": "stations"}


def structures(choice: str) -> tuple:
    """The structures of a ``--structure`` choice: ``"both"`` is modal and fem."""
    if choice == "both":
        return STRUCTURES
    if choice not in STRUCTURES:
        raise ValueError(f"structure = {choice!r}; allowed: {', '.join(STRUCTURES)}, both")
    return (choice,)


def basis_of(structure: str) -> str:
    """Interface basis of a structure: ``modal`` (modal) or ``stations`` (fem)."""
    if structure not in BASIS_OF:
        raise ValueError(f"structure = {structure!r}; allowed: {', '.join(STRUCTURES)}")
    return BASIS_OF[structure]


class CaseError(ValueError):
    """A case file holds a value that cannot be used."""


@dataclass(frozen=True)
class Case:
    """A validated case.  Lengths in m, masses in kg, angles in rad."""

    name: str
    description: str
    length: float                 # Lpp, used for lambda/L and the RAO scaling
    breadth: float                # B, used for the RAO scaling (and the box hull)
    draft: float
    x_aft: float                  # beam extent (m, same frame as x_section)
    x_fore: float
    mesh_file: str | None         # None: parametric rectangular barge
    mesh_format: str
    mesh_scale: float
    rho: float
    g: float
    depth: float                  # math.inf for deep water
    mass: object                  # float (kg/m), Table, or "displacement"
    mass_balance: bool            # scale a mass table so weight = buoyancy
    bending_stiffness: object     # float (N m2) or Table
    n_elastic_modes: int
    n_elements: int
    damping_ratio: float
    x_sections: tuple             # output sections (m)
    headings: tuple               # rad, pi = head seas
    omega_min: float
    omega_max: float
    n_omega: int
    panel_size: float             # m, for the parametric barge mesh
    memory_time: float            # s, radiation memory
    irf_dt: float                 # s, IRF time grid step
    lambda_over_L: tuple          # (first, last, count) for RAO sweeps
    wave_amplitude: float
    source: str = ""
    extra: dict = field(default_factory=dict)

    @property
    def beam_length(self) -> float:
        return self.x_fore - self.x_aft

    def key(self) -> str:
        """Hash of every value that defines the physics (for caching)."""
        d = asdict(self)
        d.pop("source", None)
        d.pop("description", None)
        if self.mesh_file:       # the mesh's content, not where the case is installed
            d["mesh_sha"] = hashlib.sha256(Path(self.mesh_file).read_bytes()).hexdigest()
            d["mesh_file"] = Path(self.mesh_file).name
        blob = json.dumps(d, sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    def wave_frequency(self, lambda_over_L: float) -> float:
        """Wave frequency (rad/s) of a wave of length lambda_over_L * L (dispersion)."""
        return frequency_from_wavelength(lambda_over_L * self.length, self.g, self.depth)

    def wave_number(self, omega: float) -> float:
        """k (rad/m) of the dispersion relation omega^2 = g k tanh(k h) in the case's
        depth: the one wave number of the nondimensional pitch (docs/conventions.md)."""
        return wavenumber(omega, self.g, self.depth)

    def scales(self, amplitude: float | None = None) -> dict:
        """Nondimensional scales of the responses to a wave of amplitude A (default the
        case's): ``M`` = rho g A L^2 B, ``V`` = rho g A L B, ``heave`` = A (m);
        pitch is scaled by A k (:meth:`wave_number`)."""
        A = self.wave_amplitude if amplitude is None else float(amplitude)
        s = self.rho * self.g * A * self.length * self.breadth
        return dict(M=s * self.length, V=s, heave=A)

    def section_index(self, x: float) -> int:
        """Index of the output section nearest to x (m)."""
        xs = self.x_sections
        return min(range(len(xs)), key=lambda k: abs(xs[k] - x))

    @property
    def midship_section(self) -> int:
        """Index of the output section nearest to L/2."""
        return self.section_index(self.length / 2)


def builtin_cases() -> list[str]:
    return sorted(p.stem for p in CASES_DIR.glob("*.toml"))


def resolve(case: str | Path | Case | None) -> Case:
    """Load a case from a built-in name, a TOML path, or pass a Case through."""
    if isinstance(case, Case):
        return case
    if case is None:
        case = DEFAULT_CASE
    path = Path(case)
    if path.suffix != ".toml" and not path.exists():
        path = CASES_DIR / f"{case}.toml"
        if not path.exists():
            raise CaseError(
                f"case {case!r} is neither a built-in case ({', '.join(builtin_cases())}) "
                f"nor a path to a TOML file")
    if not path.exists():
        raise CaseError(f"case file {str(path)!r} does not exist")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as err:
        raise CaseError(f"case file {str(path)!r} is not valid TOML: {err}") from err
    return from_dict(data, base_dir=path.parent, source=str(path))


# --- validation helpers -----------------------------------------------------

def _num(d, key, default=None, *, positive=False, nonneg=False, allow_inf=False, where=""):
    val = d.get(key, default)
    name = f"{where}{key}"
    if val is None:
        raise CaseError(f"{name} is required (a number)")
    if isinstance(val, str) and val.lower() in ("inf", "deep", "infinity"):
        val = math.inf
    try:
        val = float(val)
    except (TypeError, ValueError):
        raise CaseError(f"{name} = {val!r} is not a number") from None
    if math.isnan(val) or (math.isinf(val) and not allow_inf):
        raise CaseError(f"{name} = {val} must be a finite number")
    if positive and not val > 0:
        raise CaseError(f"{name} = {val} must be > 0")
    if nonneg and not val >= 0:
        raise CaseError(f"{name} = {val} must be >= 0")
    return val


def _int(d, key, default, *, minimum, where=""):
    val = d.get(key, default)
    if isinstance(val, bool) or not isinstance(val, (int, float)) or int(val) != val:
        raise CaseError(f"{where}{key} = {val!r} must be an integer")
    if val < minimum:
        raise CaseError(f"{where}{key} = {val} must be >= {minimum}")
    return int(val)


def make_table(x, value, kind="linear", name="table", positive=True, scale_x=1.0) -> Table:
    """Build and check a :class:`Table` (strictly increasing x, finite values)."""
    x = np.asarray(x, dtype=float) * scale_x
    v = np.asarray(value, dtype=float)
    if kind not in ("linear", "step"):
        raise CaseError(f"{name}.kind = {kind!r}; allowed: 'linear', 'step'")
    if x.ndim != 1 or len(x) < 2:
        raise CaseError(f"{name}.x needs at least 2 points, got {x.tolist()}")
    if not np.all(np.isfinite(x)) or not np.all(np.isfinite(v)):
        raise CaseError(f"{name} holds NaN or inf: x={x.tolist()}, value={v.tolist()}")
    bad = np.nonzero(np.diff(x) <= 0)[0]
    if len(bad):
        i = int(bad[0])
        raise CaseError(
            f"{name}.x must be strictly increasing; x[{i}] = {x[i]} is followed by "
            f"x[{i + 1}] = {x[i + 1]}")
    want = len(x) if kind == "linear" else len(x) - 1
    if len(v) != want:
        raise CaseError(f"{name}: kind {kind!r} needs {want} values for {len(x)} x points, "
                        f"got {len(v)}")
    if positive and np.any(v <= 0):
        i = int(np.nonzero(v <= 0)[0][0])
        raise CaseError(f"{name}.value[{i}] = {v[i]} must be > 0")
    return Table(tuple(x.tolist()), tuple(v.tolist()), kind)


def _distribution(d, key, where, base_dir, scale_len, unit_scale):
    """A uniform number or a table {x, value, kind} or {csv, ...}."""
    val = d.get(key)
    name = f"{where}{key}"
    if isinstance(val, dict):
        return make_table(val.get("x"), np.asarray(val.get("value"), float) * unit_scale,
                          val.get("kind", "linear"), name=name, scale_x=scale_len)
    return _num(d, key, positive=True, where=where) * unit_scale


def from_dict(data: dict, base_dir: Path = CASES_DIR, source: str = "") -> Case:
    """Validate a parsed case dictionary into a :class:`Case`."""
    hull = data.get("hull", {})
    env = data.get("environment", {})
    st = data.get("structure", {})
    hy = data.get("hydro", {})
    wv = data.get("waves", {})
    name = str(data.get("name", Path(source).stem if source else "case"))

    mesh_file = hull.get("mesh")
    scale = _num(hull, "scale", 1.0, positive=True, where="hull.")
    length = _num(hull, "length", positive=True, where="hull.")
    breadth = _num(hull, "breadth", positive=True, where="hull.")
    draft = _num(hull, "draft", positive=True, where="hull.")
    if mesh_file is not None:
        mpath = (base_dir / mesh_file).resolve()
        if not mpath.exists():
            raise CaseError(f"hull.mesh = {mesh_file!r}: file {mpath} does not exist")
        mesh_file = str(mpath)
        x_aft = _num(hull, "x_aft", positive=False, where="hull.") * scale
        x_fore = _num(hull, "x_fore", positive=False, where="hull.") * scale
    else:
        x_aft, x_fore = 0.0, length
    if not x_fore > x_aft:
        raise CaseError(f"hull.x_fore = {x_fore} must be greater than hull.x_aft = {x_aft}")

    rho = _num(env, "rho", 1025.0, positive=True, where="environment.")
    g = _num(env, "g", 9.81, positive=True, where="environment.")
    depth = _num(env, "depth", math.inf, positive=True, allow_inf=True, where="environment.")

    mass_spec = data.get("mass", {"kind": "displacement"})
    mass_balance = bool(mass_spec.get("balance_to_displacement", False))
    mkind = mass_spec.get("kind", "uniform")
    if mkind == "displacement":
        mass = "displacement"
    elif mkind == "uniform":
        mass = _num(mass_spec, "per_length", positive=True, where="mass.")
    elif mkind in ("table", "linear", "step"):
        mass = make_table(np.asarray(mass_spec.get("x"), float),
                          mass_spec.get("per_length"), "step" if mkind == "step" else "linear",
                          name="mass", scale_x=scale)
    elif mkind == "segments":
        mass = _mass_segments(mass_spec, base_dir, scale, x_aft, x_fore)
    else:
        raise CaseError(f"mass.kind = {mkind!r}; allowed: 'displacement', 'uniform', "
                        f"'table', 'step', 'segments'")

    ei_spec = data.get("stiffness", {})
    if isinstance(ei_spec.get("EI"), dict):
        t = ei_spec["EI"]
        EI = make_table(t.get("x"), t.get("value"), t.get("kind", "linear"),
                        name="stiffness.EI", scale_x=scale)
    else:
        EI = _num(ei_spec, "EI", positive=True, where="stiffness.")

    n_modes = _int(st, "n_elastic_modes", 6, minimum=1, where="structure.")
    n_el = _int(st, "n_elements", 40, minimum=2, where="structure.")
    zeta = _num(st, "damping_ratio", 0.01, nonneg=True, where="structure.")
    if zeta >= 1:
        raise CaseError(f"structure.damping_ratio = {zeta} must be < 1 (a fraction, 0.01 = 1 %)")
    xs_rel = st.get("output_sections_x_over_L", [round(0.1 * i, 3) for i in range(1, 10)])
    xs = [float(v) * length for v in xs_rel]
    xs += [float(v) * scale for v in st.get("output_sections_x", [])]
    xs = sorted(set(round(v, 9) for v in xs))
    for v in xs:
        if not (x_aft <= v <= x_fore):
            raise CaseError(f"output section x = {v} m lies outside the hull [{x_aft}, {x_fore}] m")

    headings = tuple(math.radians(float(h)) for h in hy.get("headings_deg", [180.0]))
    omega_min = _num(hy, "omega_min", 0.1, positive=True, where="hydro.")
    omega_max = _num(hy, "omega_max", 4.0, positive=True, where="hydro.")
    if omega_max <= omega_min:
        raise CaseError(f"hydro.omega_max = {omega_max} must exceed hydro.omega_min = {omega_min}")
    n_omega = _int(hy, "n_omega", 40, minimum=4, where="hydro.")
    panel = _num(hy, "panel_size", max(length / 40, draft / 2), positive=True, where="hydro.")
    memory = _num(hy, "memory_time", 120.0, positive=True, where="hydro.")
    irf_dt = _num(hy, "irf_dt", 0.05, positive=True, where="hydro.")

    lol = wv.get("lambda_over_L", [0.3, 3.0, 28])
    if len(lol) != 3 or not (0 < lol[0] < lol[1]) or int(lol[2]) < 1:
        raise CaseError(f"waves.lambda_over_L = {lol!r} must be [first, last, count] "
                        f"with 0 < first < last")
    amp = _num(wv, "amplitude", 1.0, positive=True, where="waves.")

    return Case(name=name, description=str(data.get("description", "")),
                length=length * 1.0, breadth=breadth, draft=draft, x_aft=x_aft,
                x_fore=x_fore, mesh_file=mesh_file,
                mesh_format=str(hull.get("mesh_format", "hydrostar")), mesh_scale=scale,
                rho=rho, g=g, depth=depth, mass=mass, mass_balance=mass_balance,
                bending_stiffness=EI, n_elastic_modes=n_modes, n_elements=n_el,
                damping_ratio=zeta, x_sections=tuple(xs), headings=headings,
                omega_min=omega_min, omega_max=omega_max, n_omega=n_omega,
                panel_size=panel, memory_time=memory, irf_dt=irf_dt,
                lambda_over_L=(float(lol[0]), float(lol[1]), int(lol[2])),
                wave_amplitude=amp, source=source,
                extra={k: v for k, v in data.items() if k not in
                       ("name", "description", "hull", "environment", "mass", "stiffness",
                        "structure", "hydro", "waves")})


def _mass_segments(spec, base_dir, scale, x_aft, x_fore) -> Table:
    """Segmented-model mass table (CSV: mass_kg, x_aft_cut_m, x_fwd_cut_m) as a step Table.

    Masses scale with scale**3 (Froude), cuts with scale; the first and last
    segments run to the ends of the hull.
    """
    import csv
    path = (base_dir / spec.get("csv", "")).resolve()
    if not path.is_file():
        raise CaseError(f"mass.csv = {spec.get('csv')!r}: file {path} does not exist")
    rows = list(csv.DictReader(path.open()))
    cuts = [x_aft] + [float(r["x_fwd_cut_m"]) * scale for r in rows[:-1]] + [x_fore]
    masses = np.array([float(r["mass_kg"]) for r in rows]) * scale ** 3
    per_length = masses / np.diff(cuts)
    return make_table(cuts, per_length, "step", name=f"mass segments ({path.name})")
