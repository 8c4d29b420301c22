"""``stm-vis``: the solver from the command line, for people who script their designs.

Every command writes CSV (default; ``#`` lines carry the design) or JSON (``--format json``)
to standard output, or to ``--output FILE``:

    stm-vis response  --preset fig6 --stages all          # dB and phase of every stage
    stm-vis isolation --preset fig6 --target-db -120      # the paper's design question
    stm-vis surface   --n 6 --mass 0.03 --damping 10 --k-min 1 --k-max 1e5
    stm-vis peaks     --preset fig5 --dampings 1 10 100   # Fig. 5 table and Eq. 8 fits
    stm-vis cases                                         # the paper says / we compute
    stm-vis floor     --floor VC-C                        # a floor criterion as a PSD
    stm-vis budget    --preset fig6 --floor VC-C --summary
    stm-vis search    --rubber viton_toroidal_oliva1992
    stm-vis fit       measured_top.csv --preset fig6        # the model fitted to measurements
    stm-vis robustness --preset fig6 --k-spread 10 --summary
    stm-vis chain-presets                                   # literature chains: source vs ours
    stm-vis chain --preset oliva1998 --show statics         # any isolation chain
    stm-vis loop --loop-crossover-hz 300 --margins          # the STM's z feedback
    stm-vis instrument --preset oliva1998 --summary         # floor to gap, feedback off and on

Each command group is one module of this package with a ``register(subparsers)``
function; :data:`COMMAND_GROUPS` lists them, and :func:`build_parser` registers exactly
those. Errors of the project's own kinds (:class:`~vis_core.errors.StackValueError`,
:class:`~vis_core.errors.DataFileError`) print one line ``stm-vis: error: ...`` and exit
with status 2, like argparse's own usage errors; anything else is a bug and shows its
traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from ..errors import DataFileError, StackValueError
from . import budget, cases, instrument, measure, response, search, sweeps
from ._output import version

#: The command groups, in the order ``stm-vis --help`` lists them.
COMMAND_GROUPS = (response, sweeps, cases, budget, search, measure, instrument)


def build_parser(extra_groups: Sequence = ()) -> argparse.ArgumentParser:
    """The ``stm-vis`` parser with every command of :data:`COMMAND_GROUPS`, then those of
    ``extra_groups`` (modules with the same ``register(subparsers)``: the dashboard adds its
    ``report`` command this way, stm_vis_app/cli.py, so vis_core never imports the dashboard)."""
    parser = argparse.ArgumentParser(
        prog="stm-vis", description="STM vibration-isolation stack solver (Oliva et al. 1992)"
    )
    parser.add_argument("--version", action="version", version=f"stm-vis {version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for group in (*COMMAND_GROUPS, *extra_groups):
        group.register(sub)
    return parser


def main(argv: Sequence[str] | None = None, extra_groups: Sequence = ()) -> int:
    """Run ``stm-vis`` with ``argv`` (default: the process arguments); return the exit status."""
    args = build_parser(extra_groups).parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (StackValueError, DataFileError) as exc:
        print(f"stm-vis: error: {exc}", file=sys.stderr)
        return 2
