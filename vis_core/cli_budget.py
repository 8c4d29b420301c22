"""``stm-vis floor | budget | search``: issue 4's floor-to-tip subcommands.

Registered by :func:`vis_core.cli.build_parser` through :func:`add_budget_subcommands`;
output (CSV, or JSON with ``--format json``) goes to standard output or ``--output``:

    stm-vis floor  --floor VC-C                                  # criterion as a displacement PSD
    stm-vis floor  --list                                        # the named criteria
    stm-vis budget --preset fig6 --floor VC-C --head-f0 8000 --head-q 10 --target-pm 1
    stm-vis budget --preset fig6 --sinusoid-hz 800               # the paper's Fig. 6 question
    stm-vis budget --n 6 --mass 0.1 --stiffness 8.12e4 --damping 3.5 --floor-file lab.csv --summary
    stm-vis search --rubber viton_toroidal_oliva1992 --attenuation-db 120 --at-hz 800
    stm-vis search --stiffness 8.12e4 --damping 3.5 --floor VC-C --head-f0 30000 --max-mass 3
"""

from __future__ import annotations

import numpy as np

from .budget import minimum_head_resonance, minimum_head_resonance_for_floor, noise_budget, sinusoid_gap_response
from .design_space import AttenuationRequirement, DesignLimits, GapNoiseRequirement, RubberProperties, as_rubber, design_search
from .errors import DataFileError, StackValueError
from .floor import FLOOR_CRITERIA, criterion_spectrum, default_frequency_grid
from .spectrum_file import DEFAULT_MAX_BYTES, read_floor_spectrum


def _cli():
    from . import cli  # the lead's helpers: stack flags, CSV/JSON writer (imported late: no cycle)

    return cli


def _common(p):
    p.add_argument("--format", choices=["csv", "json"], default="csv")
    p.add_argument("--output", "-o", help="write to this file instead of standard output")


def _add_floor_args(p):
    g = p.add_argument_group("floor")
    g.add_argument("--floor", metavar="NAME", help=f"a criterion: {', '.join(FLOOR_CRITERIA)} (default VC-C)")
    g.add_argument("--floor-file", metavar="PATH", help="a measured spectrum (CSV; see vis_core.spectrum_file)")
    g.add_argument("--quantity", choices=["acceleration", "velocity", "displacement"], help="of --floor-file, if not in it")
    g.add_argument("--kind", choices=["psd", "third_octave_rms"], help="of --floor-file, if not in it")
    g.add_argument("--unit", help="of --floor-file's values, if not in it (e.g. um/s, g^2/Hz)")
    g.add_argument("--outside", choices=["constant_velocity", "zero", "error"], default="constant_velocity",
                   help="a criterion outside 1-80 Hz (default constant_velocity: conservative)")


def _add_head_args(p):
    g = p.add_argument_group("STM head and target")
    g.add_argument("--head-f0", type=float, default=8000.0, help="head resonance f0 [Hz] (default 8000)")
    g.add_argument("--head-q", type=float, default=10.0, help="head quality factor Q [-] (default 10)")
    g.add_argument("--target-pm", type=float, default=1.0, help="gap target [pm] (default 1)")


def _floor_from_args(args, freq_hz=None):
    if args.floor and args.floor_file:
        raise StackValueError("--floor/--floor-file", (args.floor, args.floor_file), "one of them, not both")
    if args.floor_file:
        try:
            with open(args.floor_file, "rb") as fh:
                data = fh.read(DEFAULT_MAX_BYTES + 1)
        except OSError as exc:
            raise DataFileError(f"cannot read {args.floor_file!r}: {exc.strerror}") from None
        return read_floor_spectrum(data, quantity=args.quantity, kind=args.kind, unit=args.unit,
                                   source=f"file {args.floor_file}")
    return criterion_spectrum(args.floor or "VC-C", freq_hz, outside=args.outside)


def _target_m(args) -> float:
    if not (args.target_pm > 0 and np.isfinite(args.target_pm)):
        raise StackValueError("--target-pm", args.target_pm, "a number > 0 [pm]")
    return args.target_pm * 1e-12


# -- floor ----------------------------------------------------------------------------
def cmd_floor(args) -> int:
    cli = _cli()
    if args.list:
        rows = [[c.name, c.velocity_rms, c.band_hz[0], c.band_hz[1], c.description, c.source]
                for c in FLOOR_CRITERIA.values()]
        return cli._write(args, ["name", "third_octave_velocity_rms_m_per_s", "band_low_hz", "band_high_hz",
                                 "description", "source"], rows, {"note": "flat in one-third-octave rms velocity"})
    grid = None if args.floor_file else default_frequency_grid(args.f_min, args.f_max, args.points_per_decade)
    spec = _floor_from_args(args, grid)
    rows = zip(spec.freq_hz, spec.displacement_psd, spec.velocity_psd, spec.third_octave_velocity_rms())
    return cli._write(args, ["freq_hz", "displacement_psd_m2_per_hz", "velocity_psd_m2_per_s2_per_hz",
                             "third_octave_velocity_rms_m_per_s"], list(rows),
                      {"label": spec.label, "source": spec.source})


# -- budget ---------------------------------------------------------------------------
def cmd_budget(args) -> int:
    cli = _cli()
    stack = cli._stack_from_args(args)
    target = _target_m(args)
    meta = cli._meta(stack)
    meta.update({"head_f0_hz": args.head_f0, "head_q": args.head_q, "target_m": target})
    if args.sinusoid_hz is not None:
        resp = sinusoid_gap_response(stack, args.sinusoid_hz, args.floor_amplitude_m, args.head_f0, args.head_q)
        req = minimum_head_resonance(stack, args.sinusoid_hz, args.floor_amplitude_m, target, args.head_q)
        header = ["perturbation_hz", "floor_amplitude_m", "stack_db", "top_amplitude_m", "head_gain",
                  "gap_amplitude_m", "passes", "min_head_f0_hz"]
        row = [resp.perturbation_hz, resp.floor_amplitude_m, resp.stack_db, resp.top_amplitude_m, resp.head_gain,
               resp.gap_amplitude_m, bool(resp.gap_amplitude_m <= target), req.f0_min_hz]
        return cli._write(args, header, [row], meta)
    floor = _floor_from_args(args)
    b = noise_budget(stack, floor, args.head_f0, args.head_q, target)
    meta.update({"floor": floor.label, "floor_source": floor.source, "gap_rms_m": b.gap_rms, "top_rms_m": b.top_rms,
                 "floor_rms_m": b.floor_rms, "margin_db": b.margin_db, "passes": b.passes,
                 "dominant_frequency_hz": b.dominant_frequency_hz, "integration": b.integration})
    if args.summary:
        req = minimum_head_resonance_for_floor(stack, floor, args.head_q, target)
        header = ["floor", "gap_rms_m", "target_m", "margin_db", "passes", "dominant_frequency_hz",
                  "min_head_f0_hz"]
        row = [floor.label, b.gap_rms, target, b.margin_db, b.passes, b.dominant_frequency_hz, req.f0_min_hz]
        return cli._write(args, header, [row], meta)
    rows = zip(b.freq_hz, b.floor_psd, b.top_psd, b.gap_psd, b.cumulative_gap_rms)
    return cli._write(args, ["freq_hz", "floor_psd_m2_per_hz", "top_psd_m2_per_hz", "gap_psd_m2_per_hz",
                             "cumulative_gap_rms_m"], list(rows), meta)


# -- search ---------------------------------------------------------------------------
def cmd_search(args) -> int:
    cli = _cli()
    if args.rubber:
        from .rubber import MATERIALS

        if args.rubber not in MATERIALS:
            raise StackValueError("--rubber", args.rubber, f"one of {sorted(MATERIALS)}")
        rubber = as_rubber(MATERIALS[args.rubber])
        overrides = {k: v for k, v in (("stiffness", args.stiffness), ("damping", args.damping),
                                       ("loss_factor", args.loss_factor)) if v is not None}
        if overrides:
            rubber = RubberProperties(**{**rubber.__dict__, **overrides})
    else:
        if args.stiffness is None:
            raise StackValueError("--stiffness", None, "a value [N/m] (or --rubber NAME)")
        rubber = RubberProperties(args.stiffness, args.damping or 0.0, args.loss_factor or 0.0)
    limits = DesignLimits(max_stages=args.max_stages, min_stages=args.min_stages, max_total_mass_kg=args.max_mass,
                          plate_mass_range_kg=(args.plate_mass_min, args.plate_mass_max),
                          n_plate_masses=args.plate_masses, head_mass_kg=args.head_mass)
    if args.floor or args.floor_file:
        if args.attenuation_db is not None:
            raise StackValueError("--attenuation-db", args.attenuation_db, "not with --floor/--floor-file (choose one requirement)")
        req = GapNoiseRequirement(_floor_from_args(args), args.head_f0, args.head_q, _target_m(args))
    else:
        req = AttenuationRequirement(args.at_hz, 120.0 if args.attenuation_db is None else args.attenuation_db)
    res = design_search(rubber, req, limits)
    recs = res.to_records()
    header = list(recs[0]) if recs else []
    rows = [[r[h] for h in header] for r in recs if args.all or r["feasible"]]
    meta = {"requirement": res.requirement, "rubber": f"K={rubber.stiffness:g} N/m C={rubber.damping:g} N s/m "
            f"eta={rubber.loss_factor:g}", "head_mass_kg": res.head_mass_kg, "designs": len(res)}
    if res.best_index is not None:
        b = recs[res.best_index]
        meta["best"] = f"n={b['n_stages']} plate={b['plate_mass_kg']:.4g} kg total={b['total_mass_kg']:.4g} kg " \
                       f"margin={b['margin_db']:.2f} dB"
    else:
        meta["best"] = "none passes"
    return cli._write(args, header, rows, meta)


def add_budget_subcommands(subparsers) -> None:
    """Add ``floor``, ``budget`` and ``search`` to an argparse subparsers object.

    Each sets ``func(args) -> int``, like the other ``stm-vis`` subcommands.
    """
    cli = _cli()

    p = subparsers.add_parser("floor", help="a floor criterion or measured file as a displacement PSD")
    _add_floor_args(p)
    p.add_argument("--list", action="store_true", help="list the named criteria and their sources")
    p.add_argument("--f-min", type=float, default=0.5, help="lowest frequency [Hz] (default 0.5)")
    p.add_argument("--f-max", type=float, default=2e4, help="highest frequency [Hz] (default 20000)")
    p.add_argument("--points-per-decade", type=int, default=20, help="grid density (default 20)")
    _common(p)
    p.set_defaults(func=cmd_floor)

    p = subparsers.add_parser("budget", help="floor → stack top → gap noise budget, verdict against a target")
    cli._add_stack_args(p)
    _add_floor_args(p)
    _add_head_args(p)
    p.add_argument("--summary", action="store_true", help="one row: gap rms, margin, verdict, lowest head f0")
    p.add_argument("--sinusoid-hz", type=float, help="instead: a floor sinusoid at this frequency [Hz] (paper: 800)")
    p.add_argument("--floor-amplitude-m", type=float, default=1e-6, help="its amplitude [m] (default 1e-6)")
    _common(p)
    p.set_defaults(func=cmd_budget)

    p = subparsers.add_parser("search", help="lightest uniform stack meeting an attenuation or gap-noise requirement")
    g = p.add_argument_group("rubber")
    g.add_argument("--rubber", metavar="NAME", help="a vis_core.MATERIALS key (flags below override it)")
    g.add_argument("--stiffness", type=float, help="element K [N/m]")
    g.add_argument("--damping", type=float, help="element C [N·s/m]")
    g.add_argument("--loss-factor", type=float, help="element η [-]")
    g = p.add_argument_group("limits")
    g.add_argument("--max-stages", type=int, default=8)
    g.add_argument("--min-stages", type=int, default=1)
    g.add_argument("--max-mass", type=float, default=5.0, help="total mass limit [kg] (default 5)")
    g.add_argument("--plate-mass-min", type=float, default=0.01, help="[kg] (default 0.01)")
    g.add_argument("--plate-mass-max", type=float, default=1.0, help="[kg] (default 1)")
    g.add_argument("--plate-masses", type=int, default=60, help="plate masses tried per n (default 60)")
    g.add_argument("--head-mass", type=float, default=0.0, help="STM head mass on the top plate [kg]")
    g = p.add_argument_group("requirement (attenuation by default; gap noise with --floor/--floor-file)")
    g.add_argument("--attenuation-db", type=float, help="required attenuation [dB] (default 120)")
    g.add_argument("--at-hz", type=float, default=800.0, help="at and above this frequency [Hz] (default 800)")
    _add_floor_args(p)
    _add_head_args(p)
    p.add_argument("--all", action="store_true", help="also list designs over the mass limit")
    _common(p)
    p.set_defaults(func=cmd_search)
