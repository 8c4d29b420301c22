"""The solver stays importable without the dashboard stack (GUIDE §2, rule 1)."""

import subprocess
import sys


def test_importing_vis_core_pulls_in_no_ui_package():
    code = (
        "import sys, vis_core, vis_core.cli;"
        "import vis_core as vc; vc.PAPER_CASES['fig2'];"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in {'panel','bokeh','holoviews','plotly','param'});"
        "print(','.join(bad))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_import_does_no_work():
    # the paper cases are loaded lazily: importing must not read the data file
    code = "import vis_core, sys; print(vis_core.cases.PAPER_CASES._loaded)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
