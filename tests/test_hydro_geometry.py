"""Hull sections (b, A, volume) and BEM meshes (hydroelastic.hydrodynamics.hull_geometry, hydroelastic.hydrodynamics.mesh)."""

import numpy as np
import pytest

from hydroelastic.case import resolve
from hydroelastic.hydrodynamics.hull_geometry import (HullGeometryError, _triangles, hull_sections, section_cuts)
from hydroelastic.hydrodynamics.mesh import MeshError, box_mesh, hull_mesh, load_hull_mesh

MODEL_VOLUME = 0.31109          # m3, ISSC 2021 benchmark hull at model scale
SCALE = 65.0


@pytest.fixture(scope="module")
def issc():
    return resolve("issc_6750teu")


def test_box_sections_are_exact():
    case = resolve("paper_barge")
    sec = hull_sections(case)
    x = np.linspace(0, case.length, 101)
    assert np.all(sec.breadth(x) == case.breadth)
    assert np.allclose(sec.area(x), case.breadth * case.draft, rtol=1e-15)
    assert sec.volume == pytest.approx(case.length * case.breadth * case.draft, rel=1e-15)
    assert hull_sections(case) is sec          # cached


def test_section_cuts_of_box_mesh_give_B_and_BT():
    L, B, T = 286.6, 40.0, 5.732
    hm = box_mesh(L, B, T, 5.0, lid=False)
    full = hm.mesh.merged()
    tri = _triangles(np.asarray(full.vertices), np.asarray(full.faces))
    x = np.array([0.3, 17.0, 143.3, 200.01, 286.0])
    b, a = section_cuts(tri, x)
    assert np.allclose(b, B, rtol=1e-12)
    assert np.allclose(a, B * T, rtol=1e-12)


def test_box_mesh_has_no_waterline_face_and_exact_lid():
    case = resolve("paper_barge")
    hm = hull_mesh(case)
    c = hm.mesh.faces_centers
    assert c[:, 2].max() < -1e-6, "the top face z = 0 must not be part of the hull"
    assert hm.mesh.volume == pytest.approx(case.length * case.breadth * case.draft, rel=1e-9)
    assert hm.lid.faces_areas.sum() == pytest.approx(case.length * case.breadth, rel=1e-12)
    assert np.allclose(hm.lid.faces_centers[:, 2], 0.0)
    assert hm.symmetric


def test_issc_volume_mass_and_lcg(issc):
    from hydroelastic.structure import beam_from_case
    sec = hull_sections(issc)
    target = MODEL_VOLUME * SCALE ** 3
    assert sec.volume == pytest.approx(target, rel=5e-3)          # measured: -0.02 %
    assert sec.sectional_volume == pytest.approx(sec.volume, rel=1e-4)
    # breadth from the waterline: 40 m at midship, >= 0 everywhere
    assert sec.breadth(143.3) == pytest.approx(40.0, rel=1e-3)
    assert np.all(sec.breadth_values >= 0) and np.all(sec.area_values >= 0)
    beam = beam_from_case(issc)
    assert beam.total_mass() == pytest.approx(issc.rho * sec.volume, rel=1e-6)
    # The README's "LCG 2.13 / 143.70 m" is inconsistent: 2.13 m x 65 = 138.45 m.
    # The segment table gives 2.1289 m (138.38 m); the beam with piecewise-constant
    # segment masses has x_G = 138.54 m.
    assert abs(beam.x_g() - 2.13 * SCALE) < 0.01 * issc.length
    assert abs(beam.x_g() - 143.70) > 0.01 * issc.length


def test_issc_bem_mesh_symmetric_with_lid(issc):
    hm = hull_mesh(issc)
    assert hm.symmetric and hm.nb_faces == 4968
    assert hm.mesh.vertices[:, 2].max() <= 1e-9
    assert hm.mesh.volume == pytest.approx(MODEL_VOLUME * SCALE ** 3, rel=5e-3)
    # the fitted lid covers the waterplane
    wpa = -np.sum(hm.mesh.faces_normals[:, 2] * hm.mesh.faces_areas)
    assert hm.lid.faces_areas.sum() == pytest.approx(wpa, rel=5e-3)
    assert np.all(hm.lid.faces_normals[:, 2] < 0)


def test_missing_and_unreadable_mesh(tmp_path):
    with pytest.raises(MeshError, match="does not exist"):
        load_hull_mesh(tmp_path / "nope.hst", "hydrostar")
    bad = tmp_path / "bad.hst"
    bad.write_text("this is not a mesh\n")
    with pytest.raises(MeshError, match="bad.hst"):
        load_hull_mesh(bad, "hydrostar")
    with pytest.raises(MeshError, match="panel_size"):
        box_mesh(10, 2, 1, -1.0)
    from hydroelastic.hydrodynamics.hull_geometry import _load_triangles
    with pytest.raises(HullGeometryError, match="no such file"):
        _load_triangles(str(tmp_path / "nope.hst"), "hydrostar", 1.0)


def test_a_mesh_hull_lid_close_to_the_bottom_is_judged_like_a_box_lid(issc, caplog,
                                                                     monkeypatch):
    """A mesh hull's lid panels are known only once the mesh is read: the plan then
    carries them, and a lid as close to the bottom as a box's gets the box's warning
    (draft / lid panel 0.25 to 1) or error (below 0.25), not a TypeError.  (The drafts
    here are not the mesh's: the mesh-versus-case check, which refuses them, is off.)"""
    import dataclasses
    monkeypatch.setattr("hydroelastic.hull_checks.check_mesh_hull", lambda case: None)
    import logging
    from hydroelastic.case_checks import CaseError
    from hydroelastic.hydrodynamics.database import check_for_database
    from hydroelastic.hydrodynamics.mesh import LID_CLEARANCE_GOOD, LID_CLEARANCE_MIN
    box = resolve("paper_barge")
    for draft, refused in ((3.0, False), (1.0, True)):
        ship = dataclasses.replace(issc, draft=draft, lid=True)
        caplog.clear()
        with caplog.at_level(logging.WARNING):
            if refused:
                with pytest.raises(CaseError, match=r"lid's panels of 4.67\d* m would sit 1 m "
                                                    r"above the bottom.*0.214 < 0.25"):
                    check_for_database(ship)
                continue
            hull = check_for_database(ship)
        plan = hull.info["plan"]
        lps = hull.info["lid_panel_size"]            # twice the median panel diameter
        assert plan.panel_size == lps and plan.lid_clearance == draft / lps
        assert LID_CLEARANCE_MIN < plan.lid_clearance < LID_CLEARANCE_GOOD
        assert plan.attrs()["lid_clearance_ratio"] == draft / lps
        ship_warnings = [r.getMessage() for r in caplog.records if r.levelname == "WARNING"
                         and "expect the damping a few % high" in r.getMessage()]
        assert len(ship_warnings) == 1 and "0.642 < 1.0" in ship_warnings[0]
        # the box with the same clearance: the same warning
        caplog.clear()
        with caplog.at_level(logging.WARNING):
            check_for_database(dataclasses.replace(box, lid=True,
                                                   panel_size=box.draft / plan.lid_clearance))
        assert any("expect the damping a few % high" in r.getMessage() and "0.642 < 1.0"
                   in r.getMessage() for r in caplog.records)
    # and the box with the mesh's refused clearance (1 m / lid panels) is refused too
    with pytest.raises(CaseError, match=r"lid would sit 5.732 m above the bottom panels.*"
                                        r"0.214 < 0.25"):
        check_for_database(dataclasses.replace(box, lid=True, panel_size=box.draft * lps))
