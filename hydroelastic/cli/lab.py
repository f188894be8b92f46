"""The coupling laboratory: ``coupling-study`` and ``coupling-run``."""
from __future__ import annotations

import time
from pathlib import Path

from ..studies.lab import (DEFAULT_SCALES, DEFAULT_SCHEMES, DEFAULT_STEPS, LAB_SCHEMES, PERIODS,
                           RATIO_BY, VARIANTS, coupling_study, lab_scheme, mass_ratios,
                           predicted_rho, reference_vbm, run_cell)
from .common import (Bar, add_case, add_structure, floats, ints, out_folder, positive_float,
                     positive_int)


def cmd_coupling_study(args) -> int:
    """hydroelastic coupling-study: the grid, CSV, heat maps, verdict."""
    t0 = time.perf_counter()
    variants = tuple(args.variants.split(","))
    bad = [v for v in variants if v not in VARIANTS]
    if bad:
        raise ValueError(f"--variants: {bad[0]!r}; allowed: {', '.join(VARIANTS)}")
    steps = ints(args.steps, "--steps")
    scales = floats(args.scales, "--scales")
    if any(not (s > 0) for s in scales):
        raise ValueError(f"--scales {args.scales!r}: every scale must be > 0")
    out = out_folder(args.out)
    bar = Bar("coupling study")
    try:
        res = coupling_study(args.case, args.structure, out,
                             schemes=tuple(args.schemes.split(",")), variants=variants,
                             steps=steps, scales=scales, ratio_by=args.ratio_by,
                             periods=args.periods, processes=args.processes,
                             build_dir=args.build_dir, thresholds=not args.no_thresholds,
                             progress=bar, resume=args.resume)
    finally:
        bar.close()
    print(res["verdict"])
    print(f"\nwrote {args.out}/ ({', '.join(Path(f).name for f in res['files'])}) in "
          f"{time.perf_counter() - t0:.0f} s")
    return 0


def cmd_coupling_run(args) -> int:
    """hydroelastic coupling-run: one cell of the laboratory."""
    from ..case import resolve
    from ..studies.lab.cells import check_periods
    from ..studies.prepare import prepare
    check_periods(args.periods)
    case = resolve(args.case)
    out = None if args.out is None else out_folder(args.out)     # checked before the work
    p = prepare(case, args.structure, args.build_dir)
    changes = {}
    for key in ("relaxation", "extrapolation", "omega0", "tolerance", "reuse",
                "max_iterations"):
        value = getattr(args, key)
        if value is not None:
            changes[key] = value
    sch = lab_scheme(args.scheme, **changes)
    omega = case.wave_frequency(1.0)
    ref = reference_vbm(case, args.structure, p.database, omega, args.variant, args.scale,
                        args.ratio_by)
    r = run_cell(p.structure_fmu, p.hydro_fmu, case, variant=args.variant, scheme=sch,
                 steps_per_period=args.steps, scale=args.scale, ratio_by=args.ratio_by,
                 periods=args.periods, reference=ref,
                 out_dir=out)
    ratios = mass_ratios(case, args.structure, p.database, scale=args.scale,
                         ratio_by=args.ratio_by)
    rho = predicted_rho(case, args.structure, p.database, args.variant, sch, r["dt"],
                        args.scale, args.ratio_by)
    print(f"{case.name} {args.structure}, A_inf on the {args.variant} side, scheme "
          f"{args.scheme} ({sch.kind}, {sch.extrapolation}"
          f"{', ' + sch.relaxation if sch.kind == 'iterative' else ''}), dt = T/{args.steps} = "
          f"{r['dt']:.4g} s, {args.ratio_by} scale {args.scale:g}")
    print(f"mass ratios A_inf/M: heave {ratios['heave']:.3g}, elastic_1 "
          f"{ratios['elastic_1']:.3g}, largest eigenvalue {ratios['max']:.3g}; linear "
          f"analysis: spectral radius {rho:.4f} ({'stable' if rho <= 1 + 1e-6 else 'unstable'})")
    if r["status"] == "stable":
        print(f"stable: midship VBM {r['vbm']:.5e} N m, FD {r['vbm_reference']:.5e}, error "
              f"{r['vbm_error']:+.2e}; iterations mean {r['mean_iterations']:.2f} max "
              f"{r['max_iterations']}; {r['wall_time']:.1f} s")
    else:
        print(f"{r['status']} at t = {r['t_diverged']:.4g} s ({r['failure']}); "
              f"{r['wall_time']:.1f} s")
    return 0


def register(sub) -> None:
    """Add ``coupling-study`` and ``coupling-run`` to the ``hydroelastic`` parser."""
    def common(s):
        add_case(s)
        add_structure(s, both=False)
        s.add_argument("--ratio-by", choices=list(RATIO_BY), default="added-mass",
                       help="sweep the mass ratio with added_mass_scale (on the side that "
                            "carries A_inf) or with the structure's mass_scale")
        s.add_argument("--periods", type=positive_int, default=PERIODS,
                       help="simulated wave periods per run (3 of them the ramp)")
        s.add_argument("--build-dir", default=None, help="FMU folder (default: the user cache folder)")

    s = sub.add_parser("coupling-study", help="coupling-scheme laboratory: scheme x variant x "
                                              "dt x mass ratio, heat maps, verdict")
    common(s)
    s.add_argument("--out", default="results/coupling-study")
    s.add_argument("--schemes", default=",".join(DEFAULT_SCHEMES),
                   help="comma list of: " + ", ".join(LAB_SCHEMES))
    s.add_argument("--variants", default=",".join(VARIANTS),
                   help="where A_inf and C sit: structure, hydro")
    s.add_argument("--steps", default=",".join(map(str, DEFAULT_STEPS)),
                   help="steps per wave period")
    s.add_argument("--scales", default=",".join(map(str, DEFAULT_SCALES)),
                   help="added-mass (or mass) scales")
    s.add_argument("--processes", type=positive_int, default=2)
    s.add_argument("--resume", action="store_true",
                   help="keep the cells already in OUT/study.jsonl, run the rest")
    s.add_argument("--no-thresholds", action="store_true",
                   help="skip the threshold bisections")
    s.set_defaults(func=cmd_coupling_study)

    s = sub.add_parser("coupling-run", help="one run of the coupling laboratory")
    common(s)
    s.add_argument("--variant", choices=list(VARIANTS), default="hydro",
                   help="A_inf and C on the structure or on the hydro side")
    s.add_argument("--scheme", choices=list(LAB_SCHEMES), default="iqn-ils")
    s.add_argument("--relaxation", choices=["constant", "aitken", "iqn-ils"], default=None)
    s.add_argument("--extrapolation", choices=["hold", "linear", "quadratic"], default=None)
    s.add_argument("--omega0", type=positive_float, default=None)
    s.add_argument("--tolerance", type=positive_float, default=None)
    s.add_argument("--reuse", type=int, default=None, help="IQN-ILS: past steps reused")
    s.add_argument("--max-iterations", type=positive_int, default=None)
    s.add_argument("--steps", type=positive_int, default=300, help="steps per wave period")
    s.add_argument("--scale", type=positive_float, default=1.0)
    s.add_argument("--out", default=None, help="folder for the NetCDF/CSV time series")
    s.set_defaults(func=cmd_coupling_run)
