"""``stm-vis``: vis_core's command line (vis_core/cli) and the dashboard's ``report`` command.

``stm-vis report design.json -o report.html`` writes the self-contained HTML report of a design
file saved by the dashboard (stm_vis_app/report.py). This module imports only argparse and
vis_core until the report is asked for, so a solver-only install (without the ``app`` extra)
keeps every other command and gets a clear sentence for this one.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from vis_core import cli as core_cli


def cmd_report(args: argparse.Namespace) -> int:
    try:
        from stm_vis_app import report
    except ImportError as exc:
        print(f"stm-vis: error: `stm-vis report` needs the dashboard's packages (pip install 'stm-vis[app]'): {exc}",
              file=sys.stderr)
        return 2
    return report.cmd_report(args)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("report", help="a self-contained HTML report of a design file saved by the dashboard")
    p.add_argument("design", help="a design file (JSON) saved by the dashboard's “Design (JSON)” download")
    p.add_argument("-o", "--output", default="stm-vis-report.html", help="the HTML file to write (default: %(default)s)")
    p.set_defaults(func=cmd_report)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``stm-vis`` (every vis_core command, and ``report``)."""
    return core_cli.main(argv, extra_groups=(sys.modules[__name__],))
