"""The stm-vis console script: subcommands, formats and clean errors."""

import csv
import io
import json
import subprocess
import sys

import numpy as np
import pytest

import vis_core as vc
from vis_core.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def rows(text):
    return list(csv.reader(line for line in io.StringIO(text) if not line.startswith("#")))


def test_response_csv_matches_api(capsys):
    code, out, _ = run(capsys, "response", "--n", "4", "--mass", "0.03", "--stiffness", "8.1e4", "--damping", "5", "--points", "20")
    assert code == 0
    table = rows(out)
    assert table[0] == ["freq_Hz", "stage4_dB", "stage4_phase_deg"]
    f = np.array([float(r[0]) for r in table[1:]])
    db = np.array([float(r[1]) for r in table[1:]])
    # CSV uses repr(): round-trips float64 exactly
    np.testing.assert_array_equal(db, vc.transmissibility_db(vc.Stack.uniform(4, 0.03, 8.1e4, 5), f))


def test_isolation_json_for_fig6(capsys):
    code, out, _ = run(capsys, "isolation", "--preset", "fig6", "--format", "json")
    assert code == 0
    data = json.loads(out)
    values = {r[0]: r[1] for r in data["rows"]}
    assert values["isolation_frequency"] == pytest.approx(vc.isolation_frequency(vc.paper_case("fig6").stack))
    assert values["head_resonance_required"] == pytest.approx(10 * values["isolation_frequency"])


def test_surface_and_peaks(capsys):
    code, out, _ = run(capsys, "surface", "--preset", "fig4b", "--k-points", "5", "--points", "7")
    assert code == 0
    table = rows(out)
    assert len(table) == 6 and len(table[0]) == 8
    code, out, _ = run(capsys, "peaks", "--preset", "fig5", "--fits", "--format", "json")
    assert code == 0
    fits = json.loads(out)["rows"]
    assert [r[0] for r in fits] == [1.0, 10.0, 100.0]


def test_cases_table(capsys):
    code, out, _ = run(capsys, "cases", "--case", "fig6")
    assert code == 0
    table = rows(out)
    assert {r[1] for r in table[1:]} == {"fig6_iso", "fig6_head"}


@pytest.mark.parametrize(
    "argv,needle",
    [
        (["response", "--n", "0", "--mass", "1", "--stiffness", "1"], "n=0"),
        (["response", "--n", "3", "--mass", "-1", "--stiffness", "1"], "mass=-1.0"),
        (["response", "--n", "3", "--mass", "1"], "--stiffness"),
        (["response", "--preset", "fig6", "--f-min", "10", "--f-max", "1"], "f-min"),
        (["isolation", "--preset", "nope"], "case='nope'"),
        (["isolation", "--preset", "fig2", "--target-db", "5"], "target_db"),
    ],
)
def test_errors_are_one_clean_line(capsys, argv, needle):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert err.startswith("stm-vis: error:") and needle in err and "Traceback" not in err


def test_console_script_is_installed():
    out = subprocess.run([sys.executable, "-m", "vis_core.cli", "--version"], capture_output=True, text=True)
    assert out.returncode == 0 and "stm-vis" in out.stdout
