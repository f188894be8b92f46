"""The house: three packages with imports only downward, the runtime alone in the FMUs.

- ``orchestrator`` (the co-simulation engine) imports nothing of ours;
- ``fmus`` (the FMU runtime and its builder) imports neither the application nor
  the master, and its runtime (what is vendored into every FMU) only the standard
  library, numpy, scipy and pythonfmu;
- no import circles between the modules of the three packages;
- no module over 600 lines.
Imports inside functions count like the others.
"""
import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("fmus", "orchestrator", "hydroelastic")
RUNTIME_THIRD_PARTY = {"numpy", "scipy", "pythonfmu"}
MAX_LINES = 600


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _modules() -> dict:
    return {_module_name(p): p for pkg in PACKAGES for p in sorted((ROOT / pkg).rglob("*.py"))
            if "__pycache__" not in p.parts}


_ALL: set = set()


def _imports(name: str, path: Path) -> set:
    """Absolute names of every module an import in the file names (function bodies too)."""
    is_pkg = path.name == "__init__.py"
    base = name.split(".") if is_pkg else name.split(".")[:-1]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                stem = base[:len(base) - node.level + 1]
                mod = ".".join(stem + ([node.module] if node.module else []))
            else:
                mod = node.module
            subs = {f"{mod}.{a.name}" for a in node.names}
            known = subs & set(_ALL)
            out.update(known)           # "from pkg import module" imports the module
            if known != subs:           # ... and names in pkg itself
                out.add(mod)
    return out


MODULES = _modules()
_ALL = set(MODULES)
GRAPH = {m: _imports(m, p) for m, p in MODULES.items()}


def _top(name: str) -> str:
    return name.split(".")[0]


def test_orchestrator_imports_nothing_of_ours():
    bad = {m: sorted(i for i in imps if _top(i) in ("fmus", "hydroelastic"))
           for m, imps in GRAPH.items() if _top(m) == "orchestrator"}
    assert not {m: v for m, v in bad.items() if v}


def test_fmus_imports_neither_the_application_nor_the_master():
    bad = {m: sorted(i for i in imps if _top(i) in ("orchestrator", "hydroelastic"))
           for m, imps in GRAPH.items() if _top(m) == "fmus"}
    assert not {m: v for m, v in bad.items() if v}


def test_the_runtime_needs_only_numpy_scipy_and_pythonfmu():
    from fmus.build import runtime_files
    runtime = {_module_name(ROOT / "fmus" / rel) for rel in runtime_files()}
    assert "fmus.build" not in runtime and "fmus.hydro.radiation" in runtime
    stdlib = set(sys.stdlib_module_names) | {"__future__"}
    bad = {}
    for m in runtime:
        third = {_top(i) for i in GRAPH[m]} - stdlib - {"fmus"} - RUNTIME_THIRD_PARTY
        if third:
            bad[m] = sorted(third)
    assert not bad, f"runtime modules import {bad} (allowed: {sorted(RUNTIME_THIRD_PARTY)})"


def test_no_import_circles():
    edges = {m: {i for i in imps if i in MODULES and i != m} for m, imps in GRAPH.items()}
    # a package's __init__ is not an edge of "from pkg.mod import x": only pkg.mod is
    index, low, stack, on, cycles = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in edges[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in edges:
        if v not in index:
            visit(v)
    assert not cycles


@pytest.mark.parametrize("name", sorted(MODULES))
def test_module_size(name):
    n = len(MODULES[name].read_text().splitlines())
    assert n <= MAX_LINES, f"{MODULES[name].relative_to(ROOT)} has {n} lines (> {MAX_LINES})"


def test_front_door():
    import hydroelastic
    assert hydroelastic.__version__ and hydroelastic.__version__ != "0+unknown"
    case = hydroelastic.load_case("paper_barge")
    assert case.midship_section == case.x_sections.index(case.length / 2)
    assert hydroelastic.structures("both") == ("modal", "fem")
    ref = hydroelastic.reference("paper_barge", "modal", [1.0])
    assert abs(ref["bending_moment"].values[0, case.midship_section]) > 0
    r = subprocess.run([sys.executable, "-m", "hydroelastic", "--help"], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0 and "coupling-study" in r.stdout
