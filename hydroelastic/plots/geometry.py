"""The hull and its structure (paper figs. 1-3): the BEM panel mesh with its lid, the
first flexible mode shapes, analytic beside FE."""
from __future__ import annotations

import logging
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from .common import COLORS, DPI, case_title, note, save

LOG = logging.getLogger(__name__)

HULL_COLOR, LID_COLOR = "#9ecae1", "#fdae6b"


def mesh_panel_size(case, coarse: bool = False):
    """Panel size given to :func:`~hydroelastic.hydrodynamics.mesh.hull_mesh` by the
    database build (twice the case's for a coarse box; None for a mesh file)."""
    if case.mesh_file is not None:
        return None
    return case.panel_size * (2 if coarse else 1)


def _polygons(mesh):
    """Panels of a (possibly symmetric) Capytaine mesh as an array (n, 4, 3)."""
    full = mesh.merged()
    return np.asarray(full.vertices, float)[np.asarray(full.faces)]


def _draw_3d(ax, hull_p, lid_p, case):
    polys, colors = hull_p, [HULL_COLOR] * len(hull_p)
    if lid_p is not None:       # one collection: the panels are depth-sorted together
        polys = np.concatenate([hull_p, lid_p])
        colors = colors + [LID_COLOR] * len(lid_p)
    ax.add_collection3d(Poly3DCollection(polys, facecolors=colors, edgecolor="0.3",
                                         linewidth=0.15))
    lo, hi = hull_p.reshape(-1, 3).min(axis=0), hull_p.reshape(-1, 3).max(axis=0)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], 0.0)
    span = hi - lo
    ax.set_proj_type("ortho")
    ax.set_box_aspect((span[0], 2.5 * span[1], 5 * max(span[2], 1e-9)), zoom=1.0)
    ax.view_init(elev=20, azim=-58)
    ax.set_yticks([round(lo[1]), 0, round(hi[1])])
    ax.set_zticks([round(lo[2], 1), 0])
    ax.set_xlabel("x (m)", labelpad=12)
    ax.set_ylabel("y (m)", labelpad=4)
    ax.set_zlabel("z (m)", labelpad=2)
    ax.tick_params(labelsize=7)


def _draw_projection(ax, polys, i, j, color, title, xlabel, ylabel):
    from matplotlib.collections import PolyCollection
    ax.add_collection(PolyCollection(polys[:, :, [i, j]], facecolor=color, edgecolor="0.3",
                                     linewidth=0.2))
    ax.autoscale_view()
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)


def mesh_figure(case, path, coarse: bool = False, database=None, hull=None, dpi: int = DPI):
    """The BEM mesh of a case (paper fig. 1): a 3D view, the profile and the waterplane.

    Parameters
    ----------
    case : hydroelastic.case.Case
    path : path of the PNG
    coarse : bool
        The mesh of the coarse database (twice the panel size of a parametric box).
    database : xarray.Dataset, optional
        Its panel counts are printed beside the mesh's (they match when the database
        was built on this mesh).
    hull : HullMesh, optional
        The mesh, if already built (:func:`~hydroelastic.hydrodynamics.mesh.hull_mesh`).
    dpi : int

    Returns
    -------
    pathlib.Path
    """
    from ..hydrodynamics.mesh import hull_mesh
    hull = hull or hull_mesh(case, panel_size=mesh_panel_size(case, coarse))
    hull_p = _polygons(hull.mesh)
    lid_p = None if hull.lid is None else _polygons(hull.lid)
    fig = plt.figure(figsize=(10, 7.0))
    gs = fig.add_gridspec(2, 2, height_ratios=(1.2, 1.0), hspace=0.3, wspace=0.22)
    ax3 = fig.add_subplot(gs[0, :], projection="3d")
    _draw_3d(ax3, hull_p, lid_p, case)
    side = hull_p[hull_p[:, :, 1].mean(axis=1) <= 1e-9]
    ax = fig.add_subplot(gs[1, 0])
    _draw_projection(ax, side, 0, 2, HULL_COLOR, "profile: panels of the half y <= 0",
                     "x (m, from the aft end)" if case.mesh_file is None else "x (m, from AP)",
                     "z (m)")
    ax = fig.add_subplot(gs[1, 1])
    if lid_p is not None:
        _draw_projection(ax, lid_p, 0, 1, LID_COLOR, "waterplane: lid panels", "x (m)",
                         "y (m)")
    text = (f"3D: immersed hull (blue), interior lid at z = 0 (orange); y x2.5, z x5\n"
            f"hull: {hull.nb_faces} panels, lid: {hull.nb_lid_faces} panels\n"
            f"panel size {hull.panel_size:.3g} m, xOz symmetry: "
            f"{'yes' if hull.symmetric else 'no'}")
    if database is not None and "mesh_panels" in database.attrs:
        a = database.attrs
        text += (f"\ndatabase: {int(a['mesh_panels'])} + {int(a.get('lid_panels', 0))} "
                 f"panels, waves resolved to {float(a.get('omega_resolved', np.nan)):.3g} rad/s")
    fig.text(0.01, 0.94, text, fontsize=8, va="top", bbox=dict(
        boxstyle="round,pad=0.3", facecolor="white", edgecolor="0.7"))
    src = "parametric box" if case.mesh_file is None else f"mesh {Path(case.mesh_file).name}"
    fig.suptitle(case_title(case, f"BEM panel mesh ({src}, x {case.mesh_scale:g})"
                            if case.mesh_file is not None else
                            f"BEM panel mesh ({src} L x B x T = {case.length:g} x "
                            f"{case.breadth:g} x {case.draft:g} m)", database), fontsize=11,
                 y=0.995)
    fig.subplots_adjust(left=0.07, right=0.98, top=0.95, bottom=0.08)
    ax3.set_position([-0.12, 0.40, 1.24, 0.62])   # the 3D box fills the width
    return save(fig, path, dpi)


def _mode_axes(ax, x, W, omega, L, n_show, title):
    for k in range(n_show):
        ax.plot(x / L, W[2 + k], color=COLORS[k], lw=1.4,
                label=f"mode {7 + k} (elastic {k + 1}): $\\omega_{{dry}}$ = {omega[k]:.3g} rad/s")
    ax.axhline(0.0, color="0.5", lw=0.6)
    lo, hi = float(W[2:2 + n_show].min()), float(W[2:2 + n_show].max())
    ax.set_ylim(lo - 0.05 * (hi - lo), hi + 0.35 * (hi - lo))     # room for the notes
    ax.set_xlim(0, 1)
    ax.set_xlabel("x / L (from the aft end)")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2,
              frameon=False)


def modes_figure(case, path, n_show: int = 4, modes=None, dpi: int = DPI):
    """The first flexible dry modes (paper figs. 2-3): analytic (paper eq. 5) beside FE.

    Mode shapes W(x) with the paper's normalisation (int m W^2 dx = int m dx); numbered
    like the paper (7, 8, ... after six rigid-body modes).  Prints the mass
    orthogonality of each set (:func:`hydroelastic.diagnostics.case_modes`).

    Parameters
    ----------
    case : hydroelastic.case.Case
    path : path of the PNG
    n_show : int
        Elastic modes drawn.
    modes : CaseModes, optional
        :func:`~hydroelastic.diagnostics.case_modes` of the case, if already computed.
    dpi : int

    Returns
    -------
    pathlib.Path
    """
    from ..diagnostics import case_modes
    cm = modes or case_modes(case)
    n_show = min(n_show, cm.analytic.n_elastic)
    beam = cm.beam
    x = np.linspace(beam.x_aft, beam.x_fore, 401)
    L = beam.length
    fig, axes = plt.subplots(1, 2, figsize=(11.5, 5.0), sharey=True)
    what = "the case's uniform beam" if cm.case_is_uniform else "uniform beam, same L and mass"
    _mode_axes(axes[0], x - beam.x_aft, cm.analytic(x), cm.omega_analytic, L, n_show,
               f"analytic free-free modes (paper eq. 5): {what}")
    _mode_axes(axes[1], x - beam.x_aft, cm.fe(x), cm.omega_fe, L, n_show,
               f"FE dry modes: {cm.n_elements} Hermite elements, the case's m(x), EI(x)")
    axes[0].set_ylabel(r"W(x) (-), $\int m W^2 dx = \int m\, dx$")
    n_all = cm.analytic.n_modes
    note(axes[0], f"mass orthogonality of all {n_all} modes (heave, pitch, elastic):\n"
                  f"max $|G_{{ij}}|_{{i \\neq j}}$ = {cm.orthogonality_analytic:.1e}",
         loc="upper right")
    note(axes[1], f"max $|G_{{ij}}|_{{i \\neq j}}$ = {cm.orthogonality_fe:.1e} with m(x) "
                  f"({n_all} modes),\n{cm.orthogonality_fe_matrix:.1e} with the FE mass "
                  f"matrix,\nwhose total mass differs from $\\int m\\,dx$ by "
                  f"{cm.fe_mass_error:+.1e}", loc="upper right")
    if not cm.case_is_uniform:
        tw = axes[1].twinx()
        xs = np.linspace(beam.x_aft, beam.x_fore, 2001)
        tw.fill_between((xs - beam.x_aft) / L, beam.m(xs) / 1e3, color="0.85", step="mid",
                        zorder=0, label="m(x)")
        tw.set_ylim(0, 4 * float(np.max(beam.m(xs))) / 1e3)
        tw.set_ylabel("m(x) (t/m), grey", color="0.45")
        tw.tick_params(labelsize=7, colors="0.45")
        axes[1].set_zorder(tw.get_zorder() + 1)
        axes[1].patch.set_visible(False)
    fig.suptitle(case_title(case, "first four flexible dry modes; mass orthogonality "
                            r"$G_{ij} = \int m W_i W_j dx\, / \sqrt{\int m W_i^2 dx "
                            r"\int m W_j^2 dx}$"), fontsize=10)
    fig.tight_layout()
    return save(fig, path, dpi)
