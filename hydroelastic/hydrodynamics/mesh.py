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
for a mesh hull it is ``mesh.generate_lid``.
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

LOG = logging.getLogger(__name__)


class MeshError(ValueError):
    """A hull mesh cannot be built or read."""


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
             x_aft: float = 0.0, lid: bool = True) -> HullMesh:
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
    """
    import capytaine as cpt
    from capytaine.meshes.meshes import Mesh
    ps = _check_panel_size(panel_size)
    for name, v in (("length", length), ("breadth", breadth), ("draft", draft)):
        if not (v > 0 and math.isfinite(v)):
            raise MeshError(f"box {name} = {v!r} must be a positive finite length (m)")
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
        raw = cpt.load_mesh(str(path), file_format=file_format)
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
            "volume_m3": float(mesh.volume)}
    LOG.info("mesh %s x %.4g: %d immersed panels (median diameter %.3g m, symmetric %s, "
             "half mismatch %s m), %d lid panels, volume %.6g m3", path.name, scale,
             mesh.nb_faces, 2 * radius, symmetric, mismatch,
             0 if lid_mesh is None else lid_mesh.nb_faces, mesh.volume)
    return HullMesh(mesh, lid_mesh, 2 * radius, str(path), symmetric, info)


def hull_mesh(case, panel_size: float | None = None, lid: bool = True) -> HullMesh:
    """The immersed hull mesh of a case, full scale, with a lid for the irregular frequencies.

    Parameters
    ----------
    case : hydroelastic.case.Case
    panel_size : float, optional
        Panel size (m) of the parametric barge (default ``case.panel_size``);
        for a mesh file it sets the lid's panel size only.
    lid : bool
        Add the interior lid (default True; False only to demonstrate the
        irregular frequencies).

    Returns
    -------
    HullMesh
    """
    if case.mesh_file is None:
        ps = case.panel_size if panel_size is None else panel_size
        return box_mesh(case.length, case.breadth, case.draft, ps, x_aft=case.x_aft, lid=lid)
    return load_hull_mesh(case.mesh_file, case.mesh_format, case.mesh_scale, lid=lid,
                          lid_panel_size=panel_size)
