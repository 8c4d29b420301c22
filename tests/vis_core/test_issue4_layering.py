"""Issue-4 modules import without the dashboard stack and do no work at import (GUIDE §2)."""

import subprocess
import sys

MODULES = ["floor", "spectrum_file", "head", "budget", "design_space", "damping_models", "cli_budget"]


def test_issue4_modules_pull_in_no_ui_package():
    code = (
        "import sys, importlib;"
        + "".join(f"importlib.import_module('vis_core.{m}');" for m in MODULES)
        + "bad = sorted(m for m in sys.modules if m.split('.')[0] in {'panel','bokeh','holoviews','plotly','param'});"
        "print(','.join(bad))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
