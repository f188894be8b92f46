"""The ``hydroelastic`` command line.  Only this module prints.

Commands: ``modes``, ``build`` (more: ``hydroelastic --help``).  Every command
takes ``--case NAME`` (built-in) or ``--case path/to/case.toml``.
"""
from __future__ import annotations

import argparse
import csv
import logging
import math
import sys
import time
from pathlib import Path

import numpy as np

LOG = logging.getLogger(__name__)


def _add_case(p):
    p.add_argument("--case", default="paper_barge",
                   help="built-in case (paper_barge, issc_6750teu) or a case TOML file")


def cmd_modes(args) -> int:
    """Dry natural frequencies: modal (analytic or FE-derived) vs FE, side by side."""
    from hydroelastic.case import resolve
    from hydroelastic.structure import beam_from_case
    from fmus.structure.fem import BeamFE
    from fmus.structure.modes import dry_frequency
    case = resolve(args.case)
    beam = beam_from_case(case)
    n = args.n_modes
    fe = BeamFE(beam, args.elements or case.n_elements)
    w_fe, _ = fe.dry_modes(n)
    uni = beam.uniform_values()
    if uni is not None:
        m, EI = uni
        w_mod = [dry_frequency(k, EI, m, beam.length) for k in range(1, n + 1)]
        label = "analytic"
    else:
        w_mod, _ = BeamFE(beam, max(160, 4 * fe.n_elements)).dry_modes(n)
        label = "FE-fine"
    rows = []
    print(f"case {case.name}: dry natural frequencies, {fe.n_elements} FE elements "
          f"vs {label} modes")
    print(f"{'mode':>4} {label + ' rad/s':>14} {'Hz':>9} {'FE rad/s':>12} {'Hz':>9} "
          f"{'rel. diff':>10}")
    for k in range(n):
        wm, wf = float(w_mod[k]), float(w_fe[k])
        rel = wf / wm - 1
        rows.append(dict(mode=k + 1, omega_modal=wm, f_modal=wm / 6.283185307179586,
                         omega_fem=wf, f_fem=wf / 6.283185307179586, rel_diff=rel))
        print(f"{k + 1:>4} {wm:14.5f} {wm / 6.283185307179586:9.4f} {wf:12.5f} "
              f"{wf / 6.283185307179586:9.4f} {rel:10.2e}")
    if args.out:
        out = Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        with out.open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
        print(f"wrote {out}")
    return 0


def cmd_build(args) -> int:
    """Build the FMUs of a case."""
    from hydroelastic.build import build_all
    kinds = ("modal", "fem") if args.structure == "both" else (args.structure,)
    t0 = time.perf_counter()
    built = build_all(args.case, args.out, kinds, with_hydro=not args.no_hydro,
                      force=args.force)
    for name, path in built.items():
        print(f"{name:18s} {path}")
    print(f"done in {time.perf_counter() - t0:.1f} s")
    return 0


def _lambdas(text):
    try:
        a, b, n = (float(v) for v in text.split(":"))
        return list(np.linspace(a, b, int(n)))
    except ValueError:
        return [float(v) for v in text.split(",")]


class _Bar:
    """A tqdm progress bar driven by fractions."""

    def __init__(self, desc):
        from tqdm import tqdm
        self.bar = tqdm(total=1000, desc=desc, leave=False, file=sys.stderr,
                        bar_format="{l_bar}{bar}| {elapsed}<{remaining}")

    def __call__(self, fraction):
        n = int(1000 * min(max(fraction, 0.0), 1.0))
        self.bar.update(n - self.bar.n)

    def close(self):
        self.bar.close()


def _scheme(args):
    from orchestrator.system import Scheme
    kind = args.scheme
    order = ["hydro", "structure"]
    if kind == "gauss-seidel-reverse":
        kind, order = "gauss-seidel", ["structure", "hydro"]
    if kind == "iterative":
        return Scheme(kind="iterative", order=order, extrapolation="linear",
                      relaxation="aitken", iteration="gauss-seidel", tolerance=1e-6)
    return Scheme(kind=kind, order=order, extrapolation=args.extrapolation)


def _write_csv(path, rows):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return path


def _run_figures(case, runs, out, tag):
    from hydroelastic import plots
    sc = case.scales()
    xs = list(case.x_sections)
    j = case.midship_section
    jq = case.section_index(case.length / 4)
    files = [
        plots.time_signal_figure(runs, f"structure.M[{j + 1}]", sc["M"], r"VBM / $\rho g A L^2 B$",
                                 f"{case.name}: midship VBM, {tag}", out / "fig6_vbm_time.png"),
        plots.distribution_figure(runs, "M", sc["M"], case.length, r"VBM / $\rho g A L^2 B$",
                                  f"{case.name}: VBM amplitude along the hull, {tag}",
                                  out / "fig7_vbm_along.png"),
        plots.time_signal_figure(runs, f"structure.V[{jq + 1}]", sc["V"], r"VSF / $\rho g A L B$",
                                 f"{case.name}: VSF at x = L/4, {tag}", out / "fig9_vsf_time.png"),
        plots.distribution_figure(runs, "V", sc["V"], case.length, r"VSF / $\rho g A L B$",
                                  f"{case.name}: VSF amplitude along the hull, {tag}",
                                  out / "fig10_vsf_along.png")]
    return files, j, jq


def cmd_run(args) -> int:
    """One regular-wave co-simulation: signals, distributions, CSV + NetCDF + PNG."""
    from hydroelastic.case import resolve
    from hydroelastic.studies.runs import prepare, wave_run
    case = resolve(args.case)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    kinds = ("modal", "fem") if args.structure == "both" else (args.structure,)
    runs = []
    for kind in kinds:
        p = prepare(case, kind, coarse=getattr(args, "coarse", False))
        bar = _Bar(f"{kind} lambda/L={args.lambda_over_L}")
        periods = None
        try:
            r = wave_run(case, kind, args.lambda_over_L, dt=args.dt, prepared=p, out_dir=out,
                         progress=bar, scheme=_scheme(args),
                         **({} if args.t_end is None else dict(
                             periods=args.t_end * case.wave_frequency(args.lambda_over_L)
                             / (2 * math.pi))))
        finally:
            bar.close()
        runs.append(r)
    sc = case.scales()
    rows = []
    for r in runs:
        for j, x in enumerate(r.x_section):
            rows.append(dict(structure=r.structure, x=x, x_over_L=x / case.length,
                             M=r.amplitudes["M"][j], M_fd=r.reference["M"][j],
                             V=r.amplitudes["V"][j], V_fd=r.reference["V"][j],
                             M_nd=r.amplitudes["M"][j] / sc["M"],
                             V_nd=r.amplitudes["V"][j] / sc["V"]))
    _write_csv(out / "amplitudes.csv", rows)
    files, j, jq = _run_figures(case, runs, out, f"lambda/L = {args.lambda_over_L:g}")
    print(f"{case.name}, lambda/L = {args.lambda_over_L:g}, omega = "
          f"{runs[0].omega:.4f} rad/s, dt = {runs[0].step_size:.4g} s, scheme {args.scheme}")
    print(f"{'structure':>9} {'M mid (N m)':>13} {'FD':>13} {'err':>9} {'V L/4 (N)':>12} "
          f"{'FD':>12} {'err':>9}")
    for r in runs:
        print(f"{r.structure:>9} {r.amplitudes['M'][j]:13.5e} {r.reference['M'][j]:13.5e} "
              f"{r.error('M', j):9.2e} {r.amplitudes['V'][jq]:12.5e} {r.reference['V'][jq]:12.5e} "
              f"{r.error('V', jq):9.2e}")
    print(f"wrote {out}/ (amplitudes.csv, NetCDF + CSV time series, "
          f"{', '.join(f.name for f in files)})")
    return 0


def cmd_rao(args) -> int:
    """RAO sweep over lambda/L (local processes or a dask cluster): see hydroelastic.studies.sweeps."""
    from hydroelastic.studies.sweeps import cmd_rao as sweep
    args.scheduler = getattr(args, "scheduler", None)
    args.radiation = getattr(args, "radiation", "convolution")
    return sweep(args)


def cmd_reference(args) -> int:
    """Frequency-domain RAOs alone (seconds)."""
    from hydroelastic.case import resolve
    from hydroelastic.frequency_domain import response
    from hydroelastic.hydrodynamics.database import load_database
    from hydroelastic.case import basis_of
    case = resolve(args.case)
    kinds = ("modal", "fem") if args.structure == "both" else (args.structure,)
    lambdas = _lambdas(args.lambda_over_L)
    omegas = [case.wave_frequency(l) for l in lambdas]
    sc = case.scales()
    rows = []
    for kind in kinds:
        fd = response(case, kind, load_database(case, basis_of(kind)), omegas)
        for k, (l, om) in enumerate(zip(lambdas, omegas)):
            d = dict(structure=kind, lambda_over_L=l, omega=om,
                     heave=abs(fd["heave"].values[k]) / case.wave_amplitude,
                     pitch=abs(fd["pitch"].values[k]) / (case.wave_amplitude * om**2 / case.g))
            for j, x in enumerate(case.x_sections):
                d[f"M_nd@{x / case.length:.3f}"] = abs(fd["bending_moment"].values[k, j]) / sc["M"]
            for j, x in enumerate(case.x_sections):
                d[f"V_nd@{x / case.length:.3f}"] = abs(fd["shear_force"].values[k, j]) / sc["V"]
            rows.append(d)
    path = _write_csv(Path(args.out) / "reference.csv", rows)
    xs = list(case.x_sections)
    j = case.midship_section
    tag = f"M_nd@{xs[j] / case.length:.3f}"
    print(f"{'structure':>9} {'lambda/L':>8} {'omega':>8} {'heave':>8} {'pitch':>8} {tag:>12}")
    for d in rows:
        print(f"{d['structure']:>9} {d['lambda_over_L']:8.3f} {d['omega']:8.4f} "
              f"{d['heave']:8.4f} {d['pitch']:8.4f} {d[tag]:12.5f}")
    print(f"wrote {path}")
    return 0


def cmd_database(args) -> int:
    """Build (or load) a hydrodynamic database and print its summary."""
    from hydroelastic.case import resolve
    from hydroelastic.hydrodynamics.database import load_database, save_database, summary
    case = resolve(args.case)
    t0 = time.perf_counter()
    ds = load_database(case, args.basis, progress=True)
    print(summary(ds))
    print(f"(loaded or built in {time.perf_counter() - t0:.1f} s)")
    if args.out:
        print(f"wrote {save_database(ds, args.out)}")
    return 0


def cmd_convergence(args) -> int:
    """Error of the midship VBM against the frequency domain: scheme x dt, observed order."""
    from hydroelastic.studies.runs import convergence_table
    rows = convergence_table(args.case, args.structure, args.lambda_over_L,
                             tuple(int(v) for v in args.steps.split(",")),
                             schemes=tuple(args.schemes.split(",")),
                             extrapolation=args.extrapolation)
    print(f"{args.case} {args.structure}, lambda/L = {args.lambda_over_L}, extrapolation "
          f"{args.extrapolation}: |VBM_td / VBM_fd - 1| at midship")
    print(f"{'scheme':>22} {'T/dt':>6} {'dt (s)':>8} {'error':>10} {'order':>6} {'iter':>6}")
    for r in rows:
        print(f"{r['scheme']:>22} {r['steps_per_period']:>6} {r['dt']:8.4f} {r['error']:10.3e} "
              f"{r['order']:6.2f} {r['mean_iterations']:6.2f}"
              + (f"  diverged: {r['failure'][:60]}" if r.get("failure") else ""))
    if args.out:
        print(f"wrote {_write_csv(args.out, rows)}")
    return 0


def cmd_demo(args) -> int:
    """The main job: the paper's figures 5-10 for a case, with a summary table."""
    from hydroelastic.case import resolve
    case = resolve(args.case)
    out = Path(args.out)
    t0 = time.perf_counter()
    print(f"== {case.name}: {case.description}")
    cmd_modes(argparse.Namespace(case=case.name, n_modes=6, elements=None,
                                 out=str(out / "modes.csv")))
    print()
    ns = argparse.Namespace(case=case.name, structure="both", lambda_over_L=1.0, dt=None,
                            t_end=None, out=str(out), scheme="gauss-seidel",
                            extrapolation="linear", coarse=False)
    cmd_run(ns)
    print()
    ns = argparse.Namespace(case=case.name, structure="both", lambda_over_L=args.lambdas,
                            dt=None, out=str(out), processes=args.processes)
    cmd_rao(ns)
    print(f"\ndemo done in {time.perf_counter() - t0:.0f} s; figures 5-10 in {out}/")
    return 0


def make_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="hydroelastic", description=(
        "Time-domain hydroelastic analysis of ships as FMI co-simulation units."))
    p.add_argument("-v", "--verbose", action="store_true", help="log progress details")
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser("modes", help="dry natural frequencies, modal vs FE")
    _add_case(s)
    s.add_argument("--n-modes", type=int, default=6)
    s.add_argument("--elements", type=int, default=None, help="FE elements (default: case)")
    s.add_argument("--out", default=None, help="CSV file to write")
    s.set_defaults(func=cmd_modes)

    s = sub.add_parser("demo", help="the main job: figures 5-10 of the paper for a case")
    _add_case(s)
    s.add_argument("--out", default="results/demo")
    s.add_argument("--lambdas", default="0.3:3.0:28", help="RAO points first:last:count")
    s.add_argument("--processes", type=int, default=2)
    s.set_defaults(func=cmd_demo)

    schemes = ["gauss-seidel", "gauss-seidel-reverse", "jacobi", "iterative"]
    s = sub.add_parser("run", help="one regular-wave co-simulation")
    _add_case(s)
    s.add_argument("--structure", choices=["modal", "fem", "both"], default="both")
    s.add_argument("--lambda-over-L", type=float, default=1.0)
    s.add_argument("--scheme", choices=schemes, default="gauss-seidel")
    s.add_argument("--extrapolation", choices=["hold", "linear", "quadratic"], default="linear")
    s.add_argument("--dt", type=float, default=None, help="step (s), default T/50")
    s.add_argument("--t-end", type=float, default=None, help="run length (s), default 40 T")
    s.add_argument("--coarse", action="store_true",
                   help="coarse hydrodynamic database (shipped for issc_6750teu)")
    s.add_argument("--out", default="results/run")
    s.set_defaults(func=cmd_run)

    s = sub.add_parser("rao", help="RAO sweep (co-simulation + frequency domain)")
    _add_case(s)
    s.add_argument("--structure", choices=["modal", "fem", "both"], default="both")
    s.add_argument("--lambda-over-L", default="0.3:3.0:28", help="first:last:count or a,b,c")
    s.add_argument("--dt", type=float, default=None)
    s.add_argument("--processes", type=int, default=2)
    s.add_argument("--out", default="results/rao")
    s.set_defaults(func=cmd_rao)

    s = sub.add_parser("convergence", help="scheme x dt error table and observed order")
    _add_case(s)
    s.add_argument("--structure", choices=["modal", "fem"], default="modal")
    s.add_argument("--lambda-over-L", type=float, default=1.0)
    s.add_argument("--steps", default="20,40,80,160", help="steps per wave period")
    s.add_argument("--extrapolation", choices=["hold", "linear", "quadratic"], default="linear")
    s.add_argument("--schemes", default="jacobi,gauss-seidel,gauss-seidel-reverse,iterative")
    s.add_argument("--out", default=None, help="CSV file")
    s.set_defaults(func=cmd_convergence)

    s = sub.add_parser("reference", help="frequency-domain RAOs alone")
    _add_case(s)
    s.add_argument("--structure", choices=["modal", "fem", "both"], default="both")
    s.add_argument("--lambda-over-L", default="0.3:3.0:28")
    s.add_argument("--out", default="results/reference")
    s.set_defaults(func=cmd_reference)

    s = sub.add_parser("database", help="build or load a hydrodynamic database")
    _add_case(s)
    s.add_argument("--basis", choices=["modal", "stations"], default="modal")
    s.add_argument("--out", default=None, help="NetCDF file to write")
    s.set_defaults(func=cmd_database)

    s = sub.add_parser("build", help="build the FMUs of a case")
    _add_case(s)
    s.add_argument("--out", default=None, help="build folder (default build/<case>)")
    s.add_argument("--structure", choices=["modal", "fem", "both"], default="both")
    s.add_argument("--no-hydro", action="store_true")
    s.add_argument("--force", action="store_true")
    s.set_defaults(func=cmd_build)
    # command modules of their own (system export, coupling lab, sweeps and benchmarks)
    import importlib
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return p


COMMAND_MODULES = ("hydroelastic.export", "hydroelastic.studies.lab",
                   "hydroelastic.studies.sweeps")


def main(argv=None) -> int:
    args = make_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    from hydroelastic.case import CaseError
    from orchestrator.master import MasterError
    try:
        return args.func(args)
    except (CaseError, ValueError, FileNotFoundError, MasterError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
