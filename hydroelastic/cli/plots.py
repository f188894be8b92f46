"""Figures that explain a case: ``plots`` (mesh, modes, IRFs, coefficients, state space,
and with ``--run`` the time history of one run)."""
from __future__ import annotations

from .common import Bar, add_case, out_folder, positive_int


def _verdict(ok: bool) -> str:
    return "met" if ok else "NOT MET"


def _print_numbers(case, res) -> None:
    m, irf, ss = res.modes, res.irf, res.state_space
    print(f"{case.name}: figures 1-4 and the hydrodynamic diagnostics "
          f"({'coarse' if int(res.database.attrs.get('coarse', 0)) else 'full'} database)")
    print(f"  mass orthogonality max |G_ij|, i != j: analytic {m.orthogonality_analytic:.1e}, "
          f"FE {m.orthogonality_fe:.1e} with m(x) ({m.orthogonality_fe_matrix:.1e} with the "
          f"FE mass matrix, total mass {m.fe_mass_error:+.1e})")
    print(f"  dry frequencies (rad/s), analytic: "
          f"{', '.join(f'{w:.4g}' for w in m.omega_analytic[:4])}; FE: "
          f"{', '.join(f'{w:.4g}' for w in m.omega_fe[:4])}")
    print(f"  IRF vs 2/pi int B cos (t <= {irf.t_resolved:.3g} s): error {irf.error:.2e}, "
          f"tolerance {irf.tolerance:.2e} (Ogilvie damping error): {_verdict(irf.ok)}; "
          f"tail {100 * irf.tail_share.min():.2g}-{100 * irf.tail_share.max():.2g} % of K_ii(0)")
    print(f"  state space (order {ss.order}) vs IRF: frequency-domain error "
          f"{ss.error_frequency:.2e}, tolerance {ss.tolerance:.1e}: {_verdict(ss.ok)}; "
          f"time-domain error {ss.error_time:.2e}")


def cmd_plots(args) -> int:
    """Figures 1-4 and the hydrodynamic diagnostics of a case; ``--run``: one modal run at
    lambda/L = 1 and its time history."""
    from ..case import resolve
    from ..plots import run_history_figure, write_case_figures
    case = resolve(args.case)
    out = out_folder(args.out)
    res = write_case_figures(case, out, coarse=args.coarse, dpi=args.dpi)
    _print_numbers(case, res)
    files = list(res.files)
    if args.run:
        from ..studies.prepare import prepare
        from ..studies.runs import wave_run
        p = prepare(case, "modal", coarse=args.coarse)
        bar = Bar("modal lambda/L=1")
        try:
            r = wave_run(case, "modal", 1.0, prepared=p, progress=bar)
        finally:
            bar.close()
        files.append(run_history_figure(r, out / "run_history.png", case=case, dpi=args.dpi))
        print(f"  run: modal, lambda/L = 1, omega = {r.omega:.4f} rad/s, dt = "
              f"{r.step_size:.4g} s, {'settled' if r.settled else 'NOT settled'}")
    print(f"wrote {out}/ ({', '.join(f.name for f in files)})")
    return 0


def register(sub) -> None:
    s = sub.add_parser("plots", help="figures 1-4 of a case: mesh, modes, IRFs, "
                                     "coefficients, state-space fit")
    add_case(s)
    s.add_argument("--out", default="results/plots", help="folder of the PNG files")
    s.add_argument("--coarse", action="store_true",
                   help="coarse hydrodynamic database (shipped for issc_6750teu; without it "
                        "a missing database is built by a BEM solve)")
    s.add_argument("--run", action="store_true",
                   help="also one modal run at lambda/L = 1 and its time history")
    s.add_argument("--dpi", type=positive_int, default=120, help="resolution of the PNG files")
    s.set_defaults(func=cmd_plots)
