"""Panel meshes of the immersed hull for the BEM, with an interior lid.

Two sources (the case keys of docs/cases.md):

- a case without a mesh file: the parametric rectangular barge L x B x T,
  x from 0 (aft) to L, z = 0 at the waterline, panels of about ``panel_size``
  (the case's ``hydro.panel_size`` by default).  The top face is not meshed:
  a face at z = 0 would be kept by the clipper as part of the hull and
  ruin the solution.
- a case with a mesh file: ``cpt.load_mesh``, lengths multiplied by
  ``case.mesh_scale``, clipped with ``immersed_part()``.  The panels of the
  file are used as they are (``panel_size`` only sets the lid's panels).

Both are built with the xOz reflection symmetry of Capytaine
(:class:`capytaine.ReflectionSymmetricMesh`), which halves the size of the
dense BEM systems (about 4 times faster).  A mesh file is symmetrised from
its y < 0 half when the two halves match (face centres within 10 % of the
median panel radius); otherwise the full mesh is used.

The lid is a horizontal mesh of the interior free surface (z = 0), given to
:class:`capytaine.FloatingBody` as ``lid_mesh``: the extended boundary
integral equation it defines removes the irregular frequencies (for the
paper barge the first one is near 1.4 rad/s, inside the wave range).  For
the box the lid covers the waterplane exactly with the bottom's panel grid;
for a mesh hull it is :func:`waterline_lid`.

Whether a lid is used, and how a thin box is panelled, is decided by
:func:`mesh_plan` from the case (``hydro.lid = "auto" | true | false``,
docs/hydro.md, "Thin and very flexible structures"):

- the first irregular frequency is estimated by the box formula on the
  waterplane dimensions (:func:`irregular_frequency`); ``"auto"`` uses a lid
  only when it falls inside the frequency grid (with a 10 % margin);
- a lid close to the bottom panels (draft below :data:`LID_CLEARANCE_GOOD`
  times the panel size: the lid's panels see the bottom's at a fraction of
  their size and the damping is inflated, 3 times for the 0.5 m plate with
  3.75 m panels) is never used silently: below :data:`LID_CLEARANCE_MIN` the
  build refuses it, above with a warning and the clearance in the database;
- a thin box (draft below :data:`THIN_DRAFT_RATIO` times the panel size) is
  panelled with panels graded towards its edges (:func:`graded_nodes`, edge
  panels of the draft) and integrated with Capytaine's 2 x 2 Gauss-Legendre
  quadrature: with one collocation point per panel the free-surface image of
  a bottom panel, 2 T away, is not resolved (heave damping of the plate at
  1 rad/s 19 % high with 3.75 m panels, 73 % at 1.2 rad/s).
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..bounds import rounded
from .quality import LID_CLEARANCE_GOOD, LID_CLEARANCE_MIN  # noqa: F401 (the lid rule)

LOG = logging.getLogger(__name__)


class MeshError(ValueError):
    """A hull mesh cannot be built or read."""


#: a box is "thin" (graded edges, 2 x 2 quadrature) below this draft / panel size
THIN_DRAFT_RATIO = 0.5
#: "auto" uses a lid when the first irregular frequency is below this times the grid's top
IRREGULAR_MARGIN = 1.1
#: growth ratio of the graded panels from the edges of a thin box
EDGE_GROWTH = 1.25
#: Capytaine's quadrature of the hull panels of a thin box
THIN_QUADRATURE = "Gauss-Legendre 2"
#: Shortest resolved wavelength, in maximal panel radii (Capytaine warns below 8).
RESOLVED_WAVELENGTH_RADII = 4.0
#: The same for a thin box (THIN_DRAFT_RATIO): its damping at short waves
#: is not attenuated by exp(-2 k T) (the plate: B at 2.4 rad/s 10 % of its peak, paper_barge
#: 0.6 %), and with 4 radii A and B are not consistent above ~1.3 rad/s (Ogilvie: the A_inf
#: that A(omega) implies drifts by 10 % at 1.6 rad/s, 55 % at 2.4 rad/s); Capytaine's rule
THIN_RESOLVED_WAVELENGTH_RADII = 8.0


def irregular_frequency(length: float, breadth: float, draft: float, g: float) -> float:
    """First irregular frequency (rad/s) of a box L x B x T (the waterplane dimensions).

    The irregular frequencies of the source formulation are the eigenfrequencies of
    the interior problem (phi = 0 on the wetted surface, omega^2 phi = g phi_z on the
    interior waterplane); for a box the first is the (1, 1) mode
    phi = sin(pi x / L) sin(pi y / B) sinh(k (z + T)):

        omega^2 = g k coth(k T),   k = pi sqrt(1 / L^2 + 1 / B^2).

    paper_barge 1.35 rad/s (B dips seen at 1.4-1.6 rad/s without a lid), vlfs_plate
    4.43 rad/s.
    """
    k = math.pi * math.hypot(1.0 / length, 1.0 / breadth)
    return math.sqrt(g * k / math.tanh(k * draft))


def graded_nodes(length: float, h_max: float, h_edge: float | None = None,
                 growth: float = EDGE_GROWTH, ends=(True, True)) -> np.ndarray:
    """Nodes 0 ... length with panels of ``h_edge`` at the ``ends`` marked True, growing
    by ``growth`` up to ``h_max`` (uniform in between); uniform ``h_max`` without h_edge."""
    if h_edge is None or h_edge >= h_max:
        return np.linspace(0.0, length, max(1, math.ceil(length / h_max)) + 1)
    sizes, h = [], h_edge
    while h < h_max:
        sizes.append(h)
        h *= growth
    layer = np.cumsum([0.0] + sizes)
    n_ends = int(bool(ends[0])) + int(bool(ends[1]))
    rest = length - n_ends * layer[-1]
    if rest <= 0:
        return np.linspace(0.0, length, max(1, math.ceil(length / h_edge)) + 1)
    mid = np.linspace(0.0, rest, max(1, math.ceil(rest / h_max)) + 1)
    lo = layer if ends[0] else np.zeros(1)
    parts = [lo, lo[-1] + mid[1:]]
    if ends[1]:
        parts.append(length - layer[::-1][1:])
    return np.concatenate(parts)


@dataclass(frozen=True)
class MeshPlan:
    """How a case's hull is panelled and whether it gets a lid (:func:`mesh_plan`)."""

    panel_size: float | None        # interior panel size (m); None: a mesh file's own
    lid: bool
    edge_panel_size: float | None   # graded towards the edges (thin box), else None
    quadrature: str | None          # Capytaine quadrature of the hull panels, else None
    omega_irregular: float          # first irregular frequency estimate (rad/s)
    omega_top: float                # top of the frequency grid the decision used (rad/s)
    lid_clearance: float            # draft / panel size of the lid
    lid_setting: object             # the case's hydro.lid
    reason: str
    mesh_hull: bool = False         # a mesh file's hull: panel_size is the lid's (once known)

    @property
    def thin(self) -> bool:
        """A thin box: graded edges and the 2 x 2 quadrature."""
        return self.edge_panel_size is not None

    @property
    def legacy(self) -> bool:
        """The panelling of every database before these choices (uniform, with a lid)."""
        return self.lid and self.edge_panel_size is None and self.quadrature is None

    @property
    def irregular_inside(self) -> bool:
        """The first irregular frequency falls inside the grid (with the margin)."""
        return self.omega_irregular < IRREGULAR_MARGIN * self.omega_top

    @property
    def lid_too_close(self) -> bool:
        """A lid closer to the bottom than LID_CLEARANCE_MIN: refused."""
        return self.lid and self.lid_clearance < LID_CLEARANCE_MIN

    def key_fields(self):
        """What a database key adds for this plan (None for the legacy panelling)."""
        if self.legacy:
            return None
        out = {"lid": self.lid, "edge_panel_size": self.edge_panel_size,
               "quadrature": self.quadrature, "plan": 1}
        if self.thin:       # the grid of a thin box stops at 8 panel radii per wavelength
            out["resolved_radii"] = 8.0
        return out

    def attrs(self) -> dict:
        """Database attributes of the plan."""
        return {"lid": int(self.lid), "lid_setting": str(self.lid_setting).lower(),
                "lid_reason": self.reason, "omega_irregular_estimate": self.omega_irregular,
                "lid_clearance_ratio": min(self.lid_clearance, 1e300),
                "edge_panel_size": self.edge_panel_size or 0.0,
                "panel_quadrature": self.quadrature or "one point (centroid)"}

    def lid_error(self, draft: float) -> str:
        """Why this lid is refused and what to do instead (for a CaseError)."""
        good, least = (rounded(draft / c, -1, 3) for c in (LID_CLEARANCE_GOOD, LID_CLEARANCE_MIN))
        alt = ("hydro.lid = false (or \"auto\")" if self.omega_irregular >= self.omega_top
               else f"hydro.omega_max below the irregular frequency "
                    f"{rounded(self.omega_irregular, -1, 3):g} rad/s with hydro.lid = false")
        if self.mesh_hull:      # the mesh's panels are its own: only the lid's can change
            where = (f"the lid's panels of {self.panel_size:g} m would sit {draft:g} m above "
                     f"the bottom (draft / lid panel size")
            smaller = (f"lid panels of at most {good:g} m (the build's panel_size; {least:g} m "
                       f"with a warning)")
        else:
            where = (f"the lid would sit {draft:g} m above the bottom panels of "
                     f"{self.panel_size:g} m (draft / panel size")
            smaller = (f"panels of at most {good:g} m (hydro.panel_size; {least:g} m with a "
                       f"warning)")
        return (f"hydro.lid = {str(self.lid_setting).lower()}: {where} "
                f"{self.lid_clearance:.3g} < {LID_CLEARANCE_MIN}): a lid that close inflates "
                f"the damping (measured 3x for the 0.5 m plate with 3.75 m panels); allowed: "
                f"{alt}, or {smaller}; {self.reason}")

    def lid_warning(self, draft: float) -> str:
        """The warning of a lid used although close to the bottom."""
        where = (f"the lid's panels of {self.panel_size:g} m sit {draft:g} m above the bottom "
                 f"(draft / lid panel size" if self.mesh_hull else
                 f"the lid sits {draft:g} m above bottom panels of {self.panel_size:g} m "
                 f"(draft / panel size")
        return (f"{where} {self.lid_clearance:.3g} < {LID_CLEARANCE_GOOD}): expect "
                f"the damping a few % high at the top of the wave band (+6 % at 1.5 rad/s, "
                f"+30 % at 2 rad/s measured at 0.5); {'lid ' if self.mesh_hull else ''}panels "
                f"of at most {rounded(draft / LID_CLEARANCE_GOOD, -1, 3):g} m avoid it")

    def no_lid_warning(self) -> str | None:
        """The warning of hydro.lid = false with the irregular frequency inside the grid
        (None otherwise)."""
        if self.lid or self.lid_setting is not False or not self.irregular_inside:
            return None
        return (f"no lid although the {_where(self.omega_irregular, self.omega_top)}: expect "
                f"irregular-frequency spikes in the damping there")


def _where(w_irr: float, omega_top: float) -> str:
    """Where the first irregular frequency falls (the plans' reasons and warnings)."""
    inside = w_irr < IRREGULAR_MARGIN * omega_top
    return (f"first irregular frequency {w_irr:.3g} rad/s (box formula) "
            f"{'inside' if inside else 'above'} the grid (top {omega_top:.3g} rad/s)")


def _box_max_radius(length, breadth, draft, ps, edge) -> float:
    """Largest panel half-diagonal of the (graded) box, as Capytaine's faces_radiuses."""
    dx = np.diff(graded_nodes(length, ps, edge)).max()
    dy = np.diff(graded_nodes(breadth / 2, ps, edge, ends=(True, False))).max()
    dz = np.diff(graded_nodes(draft, ps if edge is None else min(ps, edge))).max()
    return 0.5 * max(math.hypot(dx, dy), math.hypot(dx, dz), math.hypot(dy, dz))


def mesh_plan(case, panel_size: float | None = None,
              omega_top: float | None = None) -> MeshPlan:
    """The panelling and lid of a case's hull, decided before any mesh is built.

    ``panel_size`` as in :func:`hull_mesh`; ``omega_top`` the top of the frequency grid
    (default ``case.omega_max``, for a box capped at the panels' resolved frequency,
    the rule of :func:`hydroelastic.hydrodynamics.database.resolved_omega`).  A lid too
    close to the bottom is reported (``lid_too_close``), not refused here, and nothing is
    logged: ``check_for_database`` refuses it and warns (``lid_warning``,
    ``no_lid_warning``).  For a mesh hull without ``panel_size`` the lid's panel size (and
    so ``lid_clearance``) is known only once the mesh is read: ``check_for_database`` puts
    it in the plan.
    """
    setting = getattr(case, "lid", "auto")
    w_irr = irregular_frequency(case.length, case.breadth, case.draft, case.g)
    edge = quad = None
    if case.mesh_file is None:
        ps = float(case.panel_size if panel_size is None else panel_size)
        if case.draft < THIN_DRAFT_RATIO * ps:
            edge, quad = max(case.draft, ps / 8), THIN_QUADRATURE
        if omega_top is None:    # the rule of database.resolved_omega
            radii = RESOLVED_WAVELENGTH_RADII if edge is None else THIN_RESOLVED_WAVELENGTH_RADII
            r = _box_max_radius(case.length, case.breadth, case.draft, ps, edge)
            omega_top = min(case.omega_max, math.sqrt(2 * math.pi * case.g / (radii * r)))
        clearance = case.draft / ps
    else:
        ps = None if panel_size is None else float(panel_size)
        omega_top = case.omega_max if omega_top is None else omega_top
        clearance = math.inf if ps is None else case.draft / ps  # else checked on the mesh
    where = _where(w_irr, omega_top)
    if setting is True or setting is False:
        use, reason = bool(setting), f"hydro.lid = {str(setting).lower()}; {where}"
    elif setting == "auto":
        use, reason = w_irr < IRREGULAR_MARGIN * omega_top, f"hydro.lid = auto: {where}"
    else:
        raise MeshError(f"hydro.lid = {setting!r}; allowed: 'auto', true, false")
    return MeshPlan(ps, use, edge, quad, w_irr, float(omega_top), clearance, setting, reason,
                    mesh_hull=case.mesh_file is not None)


@dataclass
class HullMesh:
    """The immersed hull mesh of a case (full scale) and its interior lid.

    Attributes
    ----------
    mesh : capytaine mesh
        Immersed hull panels (normals out of the hull), possibly a
        :class:`capytaine.ReflectionSymmetricMesh`.
    lid : capytaine mesh or None
        Interior free-surface lid (z = 0) for irregular-frequency removal.
    panel_size : float
        Nominal panel size (m): the parametric barge's panels, or for a mesh
        file the median panel diameter.
    source : str
        "parametric box" or the mesh file path.
    symmetric : bool
        Whether the xOz symmetry is used.
    """

    mesh: object
    lid: object
    panel_size: float
    source: str
    symmetric: bool
    info: dict = field(default_factory=dict)

    @property
    def nb_faces(self) -> int:
        return int(self.mesh.nb_faces)

    @property
    def nb_lid_faces(self) -> int:
        return 0 if self.lid is None else int(self.lid.nb_faces)

    def body(self, dofs: dict, name: str = "hull"):
        """A :class:`capytaine.FloatingBody` with these dofs and the lid."""
        import capytaine as cpt
        return cpt.FloatingBody(mesh=self.mesh, lid_mesh=self.lid, dofs=dofs, name=name)


def _check_panel_size(panel_size, what="panel_size"):
    try:
        ps = float(panel_size)
    except (TypeError, ValueError):
        raise MeshError(f"{what} = {panel_size!r} is not a number (m)") from None
    if not (ps > 0 and math.isfinite(ps)):
        raise MeshError(f"{what} = {panel_size!r} must be a positive finite length (m)")
    return ps


def box_mesh(length: float, breadth: float, draft: float, panel_size: float,
             x_aft: float = 0.0, lid: bool = True, edge_panel_size: float | None = None,
             quadrature: str | None = None) -> HullMesh:
    """Immersed rectangular barge (no top face) with an exact interior lid.

    Parameters
    ----------
    length, breadth, draft : float
        L, B, T (m); the hull spans x in [x_aft, x_aft + L], |y| <= B/2, -T <= z <= 0.
    panel_size : float
        Target panel edge (m): ceil(dimension / panel_size) panels along each side.
    x_aft : float
        x of the aft end (m).
    lid : bool
        Add the interior lid at z = 0.
    edge_panel_size : float, optional
        Grade the panels from this size at the edges (the ends, the sides and the
        draft) up to ``panel_size`` (ratio :data:`EDGE_GROWTH`); None: uniform
        panels (``cpt.mesh_parallelepiped``, as every database before).
    quadrature : str, optional
        Capytaine quadrature of the hull panels (e.g. "Gauss-Legendre 2").
    """
    import capytaine as cpt
    from capytaine.meshes.meshes import Mesh
    ps = _check_panel_size(panel_size)
    for name, v in (("length", length), ("breadth", breadth), ("draft", draft)):
        if not (v > 0 and math.isfinite(v)):
            raise MeshError(f"box {name} = {v!r} must be a positive finite length (m)")
    if edge_panel_size is not None or quadrature is not None:
        edge = None if edge_panel_size is None else _check_panel_size(edge_panel_size,
                                                                      "edge_panel_size")
        mesh, lid_mesh, res = _graded_box(length, breadth, draft, ps, x_aft, lid, edge,
                                          quadrature)
        LOG.info("graded box mesh %.4g x %.4g x %.4g m, panels %.4g m (edges %s m, "
                 "quadrature %s): %d hull panels (%d x %d x %d), %d lid panels", length,
                 breadth, draft, ps, edge, quadrature, mesh.nb_faces, *res,
                 0 if lid_mesh is None else lid_mesh.nb_faces)
        return HullMesh(mesh, lid_mesh, ps, "parametric box", True,
                        {"resolution": res, "edge_panel_size": edge, "quadrature": quadrature})
    nx = max(1, math.ceil(length / ps))
    ny = max(1, math.ceil(breadth / 2 / ps))          # per half
    nz = max(1, math.ceil(draft / ps))
    half = cpt.mesh_parallelepiped(size=(length, breadth / 2, draft),
                                   center=(x_aft + length / 2, -breadth / 4, -draft / 2),
                                   resolution=(nx, ny, nz), missing_sides={"top", "back"},
                                   name="box_half")
    mesh = cpt.ReflectionSymmetricMesh(half, plane="xOz", name="box")
    lid_mesh = None
    if lid:
        xs = np.linspace(x_aft, x_aft + length, nx + 1)
        ys = np.linspace(-breadth / 2, 0.0, ny + 1)
        X, Y = np.meshgrid(xs, ys, indexing="ij")
        verts = np.column_stack([X.ravel(), Y.ravel(), np.zeros(X.size)])
        idx = np.arange(X.size).reshape(X.shape)
        # order (i,j) -> (i,j+1) -> (i+1,j+1) -> (i+1,j) gives normals pointing down (-z)
        faces = np.column_stack([idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(),
                                 idx[1:, 1:].ravel(), idx[1:, :-1].ravel()])
        half_lid = Mesh(verts, faces.tolist(), name="box_lid_half", auto_clean=False, auto_check=False)
        lid_mesh = cpt.ReflectionSymmetricMesh(half_lid, plane="xOz", name="box_lid")
    info = {"resolution": (nx, 2 * ny, nz)}
    LOG.info("box mesh %.4g x %.4g x %.4g m, panel %.4g m: %d hull panels (%d x %d x %d), "
             "%d lid panels", length, breadth, draft, ps, mesh.nb_faces, nx, 2 * ny, nz,
             0 if lid_mesh is None else lid_mesh.nb_faces)
    return HullMesh(mesh, lid_mesh, ps, "parametric box", True, info)


def _grid_panels(P: np.ndarray, outward) -> tuple[np.ndarray, np.ndarray]:
    """Quadrilaterals of a vertex grid P (n1, n2, 3), oriented with normals along ``outward``."""
    n1, n2 = P.shape[:2]
    idx = np.arange(n1 * n2).reshape(n1, n2)
    faces = np.column_stack([idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(),
                             idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()])
    v = P.reshape(-1, 3)
    n = np.cross(v[faces[:, 2]] - v[faces[:, 0]], v[faces[:, 3]] - v[faces[:, 1]])
    if np.dot(n.sum(axis=0), outward) < 0:
        faces = faces[:, ::-1]
    return v, faces


def _graded_box(length, breadth, draft, panel_size, x_aft, lid, edge, quadrature):
    """The y <= 0 half of a box graded towards its edges (and its lid), as Mesh objects."""
    import capytaine as cpt
    from capytaine.meshes.meshes import Mesh
    xs = x_aft + graded_nodes(length, panel_size, edge)
    ys = -breadth / 2 + graded_nodes(breadth / 2, panel_size, edge, ends=(True, False))
    zs = -draft + graded_nodes(draft, panel_size if edge is None else min(panel_size, edge))
    grids = []
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    grids.append((np.stack([X, Y, np.full_like(X, -draft)], -1), (0, 0, -1)))      # bottom
    X, Z = np.meshgrid(xs, zs, indexing="ij")
    grids.append((np.stack([X, np.full_like(X, -breadth / 2), Z], -1), (0, -1, 0)))  # side
    for x_end, sign in ((xs[0], -1), (xs[-1], 1)):                                 # ends
        Y, Z = np.meshgrid(ys, zs, indexing="ij")
        grids.append((np.stack([np.full_like(Y, x_end), Y, Z], -1), (sign, 0, 0)))
    verts, faces, off = [], [], 0
    for P, outward in grids:
        v, f = _grid_panels(P, outward)
        verts.append(v)
        faces.append(f + off)
        off += len(v)
    half = Mesh(np.vstack(verts), np.vstack(faces).tolist(), name="box_half",
                auto_clean=True, auto_check=False)
    if quadrature:
        half = half.with_quadrature(quadrature)
    mesh = cpt.ReflectionSymmetricMesh(half, plane="xOz", name="box")
    lid_mesh = None
    if lid:
        X, Y = np.meshgrid(xs, ys, indexing="ij")
        v, f = _grid_panels(np.stack([X, Y, np.zeros_like(X)], -1), (0, 0, -1))
        lid_mesh = cpt.ReflectionSymmetricMesh(
            Mesh(v, f.tolist(), name="box_lid_half", auto_clean=False, auto_check=False),
            plane="xOz", name="box_lid")
    return mesh, lid_mesh, (len(xs) - 1, 2 * (len(ys) - 1), len(zs) - 1)


def waterline_lid(mesh, panel_size: float):
    """A lid fitted to the waterline of a ship-like (xOz-symmetric, single-hull) mesh.

    The waterline breadth b(x) is cut exactly from the mesh at stations
    ``panel_size`` apart (:func:`hydroelastic.hydrodynamics.hull_geometry.section_cuts`);
    each station's half-breadth is divided into equal panels, so that the
    lid covers the waterplane up to the piecewise-linear waterline (unlike
    ``generate_lid``, which keeps only the cells of a Cartesian grid that lie
    fully inside and, on a half mesh, leaves a strip open along y = 0).
    Returns a :class:`capytaine.ReflectionSymmetricMesh` (half y <= 0) if
    ``mesh`` is one, else a full mesh, or None without a waterplane.
    """
    import capytaine as cpt
    from capytaine.meshes.meshes import Mesh
    from .hull_geometry import _triangles, section_cuts
    full = mesh.merged()
    tri = _triangles(np.asarray(full.vertices, float), np.asarray(full.faces))
    x0, x1 = float(tri[:, :, 0].min()), float(tri[:, :, 0].max())
    xf = np.linspace(x0, x1, 2001)
    bf, _ = section_cuts(tri, np.clip(xf, x0 + 1e-9 * (x1 - x0), x1 - 1e-9 * (x1 - x0)))
    wet = np.nonzero(bf > 1e-3 * max(bf.max(), 1e-12))[0]
    if len(wet) < 2:
        return None
    xa, xb = xf[wet[0]], xf[wet[-1]]
    nx = max(2, math.ceil((xb - xa) / panel_size))
    xs = np.linspace(xa, xb, nx + 1)
    half_b = 0.5 * np.maximum(section_cuts(tri, xs)[0], 0.0)
    ny = max(1, math.ceil(half_b.max() / panel_size))
    symmetric = isinstance(mesh, cpt.ReflectionSymmetricMesh)
    # y = -half_b * s: from the side y = -b/2 to the centre (or to the other side)
    s = np.linspace(1.0, 0.0, ny + 1) if symmetric else np.linspace(1.0, -1.0, 2 * ny + 1)
    X = np.repeat(xs[:, None], len(s), axis=1)
    Y = -half_b[:, None] * s[None, :]
    verts = np.column_stack([X.ravel(), Y.ravel(), np.zeros(X.size)])
    idx = np.arange(X.size).reshape(X.shape)
    faces = np.column_stack([idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(),
                             idx[1:, 1:].ravel(), idx[1:, :-1].ravel()])
    p = verts[faces]
    area = 0.5 * np.abs(np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1])[:, 2])
    faces = faces[area > 1e-6 * panel_size ** 2]
    if len(faces) == 0:
        return None
    lid = Mesh(verts, faces.tolist(), name="lid", auto_clean=False, auto_check=False)
    if np.any(lid.faces_normals[:, 2] > 0):
        lid = Mesh(verts, faces[:, ::-1].tolist(), name="lid", auto_clean=False,
                   auto_check=False)
    if symmetric:
        return cpt.ReflectionSymmetricMesh(lid, plane="xOz", name="lid")
    return lid


def load_hull_mesh(path, file_format: str, scale: float = 1.0, lid: bool = True,
                   lid_panel_size: float | None = None, symmetrize: bool = True) -> HullMesh:
    """Load a hull mesh file, scale it, keep the immersed part and add a lid.

    Parameters
    ----------
    path : str or Path
        Mesh file (any format ``capytaine.load_mesh`` reads).
    file_format : str
        Capytaine's format name (e.g. "hydrostar").
    scale : float
        Length factor to full scale.
    lid : bool
        Add an interior lid at z = 0 (``generate_lid``).
    lid_panel_size : float, optional
        Lid panel size (m); default twice the median hull panel diameter.
    symmetrize : bool
        Use the xOz symmetry when the halves match.
    """
    import capytaine as cpt
    path = Path(path)
    if not path.is_file():
        raise MeshError(f"mesh file {str(path)!r} does not exist")
    try:
        from .hull_geometry import read_mesh
        raw = read_mesh(path, file_format)
    except Exception as err:
        raise MeshError(f"mesh file {str(path)!r} (format {file_format!r}) could not be read: "
                        f"{err}") from err
    if raw.nb_faces == 0:
        raise MeshError(f"mesh file {str(path)!r} holds no panels")
    if not (scale > 0 and math.isfinite(scale)):
        raise MeshError(f"mesh_scale = {scale!r} must be a positive finite number")
    full = raw.merged()
    full = cpt.Mesh(np.asarray(full.vertices) * scale, np.asarray(full.faces).tolist(), name=path.stem,
                    auto_clean=False, auto_check=False)
    full = full.immersed_part()
    if full.nb_faces == 0:
        raise MeshError(f"mesh file {str(path)!r}: no panel below z = 0 after scaling by "
                        f"{scale}; the mesh frame must have z = 0 at the calm waterline")
    if full.volume <= 0:
        raise MeshError(f"mesh file {str(path)!r}: the immersed volume is {full.volume:.6g} m3; "
                        f"the panel normals must point out of the hull")
    radius = float(np.median(full.faces_radiuses))
    mesh, symmetric, mismatch = full, False, None
    if symmetrize:
        c = full.faces_centers
        neg = c[:, 1] < 0
        if 0 < neg.sum() and neg.sum() * 2 == full.nb_faces:
            from scipy.spatial import cKDTree
            mirrored = c[~neg] * np.array([1.0, -1.0, 1.0])
            d, _ = cKDTree(mirrored).query(c[neg])
            mismatch = float(d.max())
            if mismatch < 0.1 * radius:
                half = full.extract_faces(np.nonzero(neg)[0], name=f"{path.stem}_half")
                mesh, symmetric = cpt.ReflectionSymmetricMesh(half, plane="xOz",
                                                              name=path.stem), True
        if not symmetric:
            LOG.info("mesh %s is not xOz-symmetric (mismatch %s m): full mesh used",
                     path.name, mismatch)
    lid_mesh = None
    if lid:
        lps = 2 * (2 * radius) if lid_panel_size is None else _check_panel_size(
            lid_panel_size, "lid_panel_size")
        lid_mesh = waterline_lid(mesh, lps)
        if lid_mesh is None:
            LOG.warning("mesh %s: no interior waterplane found; no lid", path.name)
    info = {"symmetry_mismatch_m": mismatch, "median_panel_radius_m": radius,
            "lid_panel_size": (2 * (2 * radius) if lid_panel_size is None else lps) if lid else None,
            "volume_m3": float(mesh.volume)}
    LOG.info("mesh %s x %.4g: %d immersed panels (median diameter %.3g m, symmetric %s, "
             "half mismatch %s m), %d lid panels, volume %.6g m3", path.name, scale,
             mesh.nb_faces, 2 * radius, symmetric, mismatch,
             0 if lid_mesh is None else lid_mesh.nb_faces, mesh.volume)
    return HullMesh(mesh, lid_mesh, 2 * radius, str(path), symmetric, info)


def hull_mesh(case, panel_size: float | None = None, lid: bool | None = None,
              plan: MeshPlan | None = None) -> HullMesh:
    """The immersed hull mesh of a case, full scale, with a lid where the plan puts one.

    Parameters
    ----------
    case : hydroelastic.case.Case
    panel_size : float, optional
        Panel size (m) of the parametric barge (default ``case.panel_size``);
        for a mesh file it sets the lid's panel size only.
    lid : bool, optional
        Force the interior lid on or off (False to demonstrate the irregular
        frequencies); default: the plan's.
    plan : MeshPlan, optional
        Default :func:`mesh_plan` of the case and panel size: the lid (``hydro.lid``)
        and, for a thin box, graded edges and the 2 x 2 quadrature.

    Returns
    -------
    HullMesh (``info["plan"]`` holds the plan)
    """
    plan = plan or mesh_plan(case, panel_size)
    use_lid = plan.lid if lid is None else bool(lid)
    if case.mesh_file is None:
        ps = case.panel_size if panel_size is None else panel_size
        hull = box_mesh(case.length, case.breadth, case.draft, ps, x_aft=case.x_aft,
                        lid=use_lid, edge_panel_size=plan.edge_panel_size,
                        quadrature=plan.quadrature)
    else:
        hull = load_hull_mesh(case.mesh_file, case.mesh_format, case.mesh_scale, lid=use_lid,
                              lid_panel_size=panel_size)
    hull.info["plan"] = plan
    return hull
