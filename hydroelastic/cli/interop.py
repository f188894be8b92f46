"""The commands ``import-database`` and ``export-database`` (docs/interop.md).

``import-database`` reads WAMIT output (``--wamit PREFIX``: PREFIX.1, .3, .hst)
or a plain Capytaine NetCDF file (``--capytaine FILE``) with the interface fields
of a basis CSV and writes our database (:mod:`hydroelastic.interop`);
``export-database`` writes a case's database (or ``--database FILE``) as WAMIT
files, a BEMIO-style HDF5 file for WEC-Sim or HydroDyn's ``.ss`` state space with
its WAMIT files.
"""
from __future__ import annotations

import argparse
import logging
import math

from .common import add_case, out_file, out_folder, positive_float

LOG = logging.getLogger(__name__)
FORMATS = ("wamit", "bemio", "hydrodyn")


def finite_float(text) -> float:
    """argparse type: a finite number."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{text} must be a finite number")
    return v


def cmd_import_database(args) -> int:
    """Import a WAMIT or Capytaine database into our layout and write it."""
    from ..case import resolve
    from ..hydrodynamics.database import save_database, summary
    case = resolve(args.case)
    out = out_file(args.out, ".nc")
    if args.wamit:
        from ..interop.wamit import import_wamit
        ds = import_wamit(args.wamit, case, args.basis_csv, origin_x=args.origin_x,
                          ulen=args.ulen)
    else:
        from ..interop.capytaine_import import import_capytaine
        ds = import_capytaine(args.capytaine, case, args.basis_csv, origin_x=args.origin_x)
    print(summary(ds))
    print(f"  imported from {ds.attrs['import_format']} {ds.attrs['import_source']} "
          f"(origin x = {float(ds.attrs['import_origin_x']):.6g} m), basis from "
          f"{ds.attrs['basis_source']} {ds.attrs['basis_csv']}")
    print(f"wrote {save_database(ds, out)}")
    return 0


def _database(args, case):
    from ..hydrodynamics.database import load_database, read_database
    if args.database:
        ds = read_database(args.database)
        kind = str(ds.attrs.get("basis_kind"))
        if args.basis and args.basis != kind:
            raise ValueError(f"--basis {args.basis} but --database {args.database} has a "
                             f"{kind} basis; give one of them")
        if str(ds.attrs.get("case_name")) != case.name:
            LOG.warning(
                "--database %s is of case %r, --case is %r (the BEMIO body properties come "
                "from --case)", args.database, ds.attrs.get("case_name"), case.name)
        return ds
    return load_database(case, args.basis or "modal", progress=True)


def _export(fmt, ds, case, out, stem, ulen) -> dict:
    """One format: {"files": [...], "modes": {mode: dof}}."""
    if fmt == "wamit":
        from ..interop.basis import write_basis_csv
        from ..interop.wamit import export_wamit
        w = export_wamit(ds, out / stem, ulen=ulen)
        return dict(w, files=w["files"] + [write_basis_csv(out / f"{stem}_basis.csv", ds)])
    if fmt == "bemio":
        from ..interop.bemio import export_bemio
        return {"files": [export_bemio(ds, out / f"{stem}.h5", case)], "modes": {}}
    from ..interop.hydrodyn import export_hydrodyn
    return export_hydrodyn(ds, out / f"{stem}_hydrodyn")


def cmd_export_database(args) -> int:
    """Export a database as WAMIT files, a BEMIO HDF5 file or HydroDyn's state space."""
    from ..case import resolve
    from ..hydrodynamics.state_space import ensure_state_space
    case = resolve(args.case)
    out = out_folder(args.out)
    ds = _database(args, case)
    stem = f"{case.name}_{ds.attrs.get('basis_kind', 'db')}"
    formats = FORMATS if args.format == "all" else (args.format,)
    rigid = {"heave", "pitch"} & {str(d).lower() for d in ds["radiating_dof"].values}
    if "hydrodyn" in formats and not rigid:
        if args.format == "hydrodyn":
            raise ValueError(f"--format hydrodyn: the {ds.attrs.get('basis_kind')} database "
                             f"has no heave or pitch dof (HydroDyn reads rigid dofs only)")
        LOG.warning("no heave or pitch dof in the database: no HydroDyn files")
        formats = tuple(f for f in formats if f != "hydrodyn")
    # the state space: HydroDyn needs it; BEMIO's per-pair layout only fits small bases
    if "hydrodyn" in formats or ("bemio" in formats and ds.sizes["radiating_dof"] <= 12):
        ensure_state_space(ds)
    for fmt in formats:
        w = _export(fmt, ds, case, out, stem, args.ulen)
        modes = ", ".join(f"{m} {n}" for m, n in w["modes"].items())
        print(f"{fmt}: " + (f"modes {modes}; " if modes else "") +
              ", ".join(str(p) for p in w["files"]))
    return 0


def register(subparsers) -> None:
    """Add ``import-database`` and ``export-database`` to the CLI."""
    s = subparsers.add_parser("import-database", help="import a WAMIT or Capytaine database "
                              "(with a basis CSV) into our NetCDF layout")
    src = s.add_mutually_exclusive_group(required=True)
    src.add_argument("--wamit", metavar="PREFIX",
                     help="WAMIT output PREFIX.1 and PREFIX.3 (PREFIX.hst, .3fk, .3sc if "
                          "present), generalised modes 7+ included")
    src.add_argument("--capytaine", metavar="FILE",
                     help="NetCDF file written by plain Capytaine (cpt.export_dataset)")
    add_case(s)
    s.add_argument("--basis-csv", required=True, metavar="F",
                   help="interface fields: columns x (m, case frame) and one per dof, in the "
                        "source's dof order (WAMIT: increasing mode)")
    s.add_argument("--out", required=True, help="NetCDF database file to write")
    s.add_argument("--origin-x", type=finite_float, default=None,
                   help="x (m, case frame) of the source's origin, its phase reference and "
                        "rotation centre (default: midship, L/2)")
    s.add_argument("--ulen", type=positive_float, default=1.0,
                   help="WAMIT's length scale ULEN (m)")
    s.set_defaults(func=cmd_import_database)

    s = subparsers.add_parser("export-database", help="write a database as WAMIT files, a "
                              "BEMIO HDF5 file (WEC-Sim) or HydroDyn's state space")
    add_case(s)
    s.add_argument("--basis", choices=["modal", "stations"], default=None,
                   help="interface basis of the case's database (default modal)")
    s.add_argument("--database", default=None, metavar="FILE",
                   help="export this database file instead of the case's")
    s.add_argument("--format", choices=list(FORMATS) + ["all"], required=True,
                   help="wamit (.1 .3 .hst + basis CSV), bemio (.h5), hydrodyn (.ss + rigid "
                        "WAMIT files) or all")
    s.add_argument("--out", required=True, help="output folder (created if missing)")
    s.add_argument("--ulen", type=positive_float, default=1.0,
                   help="WAMIT's length scale ULEN (m) of the written files")
    s.set_defaults(func=cmd_export_database)
