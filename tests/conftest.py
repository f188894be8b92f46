import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))


@pytest.fixture(scope="session")
def paper_case():
    from hydroelastic.case import resolve
    return resolve("paper_barge")


@pytest.fixture(scope="session")
def structure_fmus(tmp_path_factory, paper_case):
    """The paper_barge structure FMUs (no hydro database: A_inf = 0)."""
    from hydroelastic.build import build_structure_fmu
    out = tmp_path_factory.mktemp("structure_fmus")
    return dict(
        modal=build_structure_fmu(paper_case, "modal", out, "modal"),
        modal_stations=build_structure_fmu(paper_case, "modal", out, "stations"),
        fem=build_structure_fmu(paper_case, "fem", out, "stations"),
    )


@pytest.fixture(scope="session")
def shipped_databases(paper_case):
    from hydroelastic.hydrodynamics.database import load_database
    return {b: load_database(paper_case, b, build=False) for b in ("modal", "stations")}


@pytest.fixture(scope="session")
def coupled_fmus(tmp_path_factory, paper_case, shipped_databases):
    """paper_barge structure + Hydro FMUs with the shipped databases baked in."""
    from hydroelastic.build import build_structure_fmu
    from hydroelastic.build import build_hydro_fmu
    out = tmp_path_factory.mktemp("coupled_fmus")
    db = shipped_databases
    return dict(
        modal=dict(structure=build_structure_fmu(paper_case, "modal", out, "modal", db["modal"]),
                   hydro=build_hydro_fmu(paper_case, "modal", out, db["modal"])),
        fem=dict(structure=build_structure_fmu(paper_case, "fem", out, "stations",
                                               db["stations"]),
                 hydro=build_hydro_fmu(paper_case, "stations", out, db["stations"])))


# pythonfmu 0.7 can corrupt the heap while the interpreter tears down FMU instances
# that were left allocated (after fmi2Fatal no call may free them): the process then
# aborts *after* every test passed, and the exit status would lie.  End the process
# with pytest's own status once the session is reported.
_EXIT = {}


def pytest_sessionfinish(session, exitstatus):
    _EXIT["status"] = int(exitstatus)


def pytest_unconfigure(config):
    import os
    if "status" in _EXIT:
        import sys
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(_EXIT["status"])
