"""``stm-vis chain``, ``loop``, ``instrument`` and ``chain-presets`` against the API, and their refusals.

The reference is the vis_core API on the same design: the CLI must write exactly what the API
computes (CSV uses repr(), which round-trips float64, so equality is exact, except where a sum's
last bit can differ between two runs: see the budget test), and refuse bad
designs and flags with the flag or field named and exit status 2.
"""

import csv
import io
import json

import numpy as np
import pytest

import vis_core as vc
from vis_core.chain import chain_statics
from vis_core.cli import main
from vis_core.cli.instrument import MAX_DESIGN_BYTES, MAX_DESIGN_DEPTH


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def table(text):
    r = list(csv.reader(line for line in io.StringIO(text) if not line.startswith("#")))
    return r[0], r[1:]


def meta(text):
    return dict(line[2:].rstrip("\n").split(": ", 1) for line in io.StringIO(text) if line.startswith("# "))


def column(header, body, name):
    return np.array([float(r[header.index(name)]) for r in body])


@pytest.fixture
def design(tmp_path, capsys):
    path = tmp_path / "stm.json"
    code, _, err = run(capsys, "chain", "--preset", "oliva1998", "--show", "design", "-o", path)
    assert code == 0 and err == ""
    return path


def test_design_file_round_trips_the_preset(design):
    inst = vc.Instrument.from_dict(json.loads(design.read_text()))
    ref = vc.chain_preset("oliva1998").instrument
    f = np.geomspace(0.5, 2e4, 50)
    np.testing.assert_array_equal(inst.chain.transmissibility(f), ref.chain.transmissibility(f))
    assert inst.loop == ref.loop and inst.head_f0_hz == ref.head_f0_hz


def test_chain_response_is_the_apis(capsys, design):
    code, out, _ = run(capsys, "chain", "--design", design, "--nodes", "all", "--points", "30")
    assert code == 0
    header, body = table(out)
    chain = vc.Instrument.from_dict(json.loads(design.read_text())).chain
    f = column(header, body, "freq_hz")
    fr = chain.frequency_response(f)
    assert len(header) == 1 + 2 * chain.n
    for k in range(chain.n):
        np.testing.assert_array_equal(column(header, body, f"node{k + 1}_db"), fr.magnitude_db[k])
        np.testing.assert_array_equal(column(header, body, f"node{k + 1}_phase_deg"), fr.phase_deg[k])


def test_chain_statics_validity_and_modes(capsys, design):
    chain = vc.Instrument.from_dict(json.loads(design.read_text())).chain
    code, out, err = run(capsys, "chain", "--design", design, "--show", "statics")
    assert code == 0 and err == ""
    header, body = table(out)
    st = chain_statics(chain)
    assert len(body) == chain.n
    np.testing.assert_array_equal(column(header, body, "deflection_m"), [s.deflection_m for s in st.elements])
    assert float(meta(out)["total_height_loaded_m"]) == st.total_height_loaded_m
    code, out, _ = run(capsys, "chain", "--design", design, "--show", "validity")
    header, body = table(out)
    v = chain.validity()
    np.testing.assert_array_equal(column(header, body, "frequency_hz"), [x.frequency_hz for x in v.limits])
    assert float(meta(out)["lowest_hz"]) == v.lowest_hz
    code, out, _ = run(capsys, "chain", "--design", design, "--show", "modes")
    header, body = table(out)
    np.testing.assert_array_equal(column(header, body, "natural_frequency_hz"), chain.modes().natural_frequencies_hz)


def test_overloaded_element_is_a_warning_on_stderr(capsys, tmp_path):
    path = tmp_path / "heavy.json"
    chain = vc.Chain([vc.SpringDamper.viton_oliva1992(), vc.RigidMass(3.0)])  # 29 N on a ring measured to 12 N
    path.write_text(json.dumps(chain.to_dict()))
    code, out, err = run(capsys, "chain", "--design", path, "--show", "statics")
    assert code == 0 and "stm-vis: warning:" in err and "12 N" in err
    code, out, err = run(capsys, "instrument", "--design", path, "--summary")
    assert code == 0 and "BEYOND" in err and table(out)[1][0][table(out)[0].index("statics_ok")] == "False"


def test_loop_margins_and_response_are_the_apis(capsys):
    # a PI loop whose zero lies above its crossover: stable (one below it keeps |L| ≈ f_c/f_z > 1
    # up to the piezo peak, which the CLI refuses like any unstable loop)
    loop = vc.FeedbackLoop.pi(300.0, 3000.0, delay_s=5e-6)
    flags = ("--loop-crossover-hz", 300, "--loop-zero-hz", 3000, "--delay-s", 5e-6)
    code, out, _ = run(capsys, "loop", *flags, "--margins")
    assert code == 0
    header, body = table(out)
    m = loop.margins()
    assert float(body[0][header.index("phase_margin_deg")]) == m.phase_margin_deg
    assert float(body[0][header.index("gain_margin_db")]) == m.gain_margin_db
    assert json.loads(meta(out)["loop"]) == loop.to_dict()
    code, out, _ = run(capsys, "loop", *flags, "--points", "25", "--format", "json")
    data = json.loads(out)
    f = np.array([r[0] for r in data["rows"]])
    r = loop.response(f)
    np.testing.assert_array_equal([row[data["columns"].index("sensitivity_db")] for row in data["rows"]],
                                  r.sensitivity_db)


def test_loop_flags_override_a_presets_loop(capsys):
    base = vc.chain_preset("oliva1998").instrument.loop
    code, out, _ = run(capsys, "loop", "--preset", "oliva1998", "--piezo-q", 5, "--margins")
    assert code == 0
    assert json.loads(meta(out)["loop"]) == base.replace(piezo_q=5.0).to_dict()


def test_unstable_loop_is_refused_naming_the_margin(capsys, design):
    code, out, err = run(capsys, "loop", "--loop-crossover-hz", 10e3, "--margins")
    assert code == 2 and out == "" and "gain margin" in err and err.startswith("stm-vis: error:")
    code, out, err = run(capsys, "instrument", "--design", design, "--loop-crossover-hz", 10e3)
    assert code == 2 and "gain margin" in err


def test_instrument_summary_is_the_apis_budget(capsys, design):
    inst = vc.Instrument.from_dict(json.loads(design.read_text()))
    b = inst.budget("VC-C")
    code, out, _ = run(capsys, "instrument", "--design", design, "--floor", "VC-C", "--summary")
    assert code == 0
    header, body = table(out)
    row = dict(zip(header, body[0]))
    # The CSV round-trips float64 (repr), but the budget is a sum of many terms, and numpy's SIMD
    # reductions may add them in an order that depends on the arrays' memory alignment: the same
    # budget computed twice in one process has differed in its last bit (0.3301609883902116 against
    # …115 pm, seen on one machine and not another). So the rms values agree to 1e-15 (≈ 5 ulp).
    assert float(row["gap_rms_loop_off_pm"]) == pytest.approx(b.gap_rms_loop_off_m * 1e12, rel=1e-15, abs=0)
    assert float(row["gap_rms_loop_on_pm"]) == pytest.approx(b.gap_rms_loop_on_m * 1e12, rel=1e-15, abs=0)
    assert float(row["topography_rms_pm"]) == pytest.approx(b.topography_rms_m * 1e12, rel=1e-15, abs=0)
    assert (float(row["band_low_hz"]), float(row["band_high_hz"])) == b.band_hz
    assert float(row["phase_margin_deg"]) == pytest.approx(b.loop_margins.phase_margin_deg, rel=1e-15, abs=0)
    assert "feedback on" in meta(out)["verdict"] and "pm rms" in meta(out)["verdict"]
    code, out, _ = run(capsys, "instrument", "--design", design, "--loop-off", "--summary", "--format", "json")
    data = json.loads(out)
    row = dict(zip(data["columns"], data["rows"][0]))
    assert row["gap_rms_loop_on_pm"] is None and row["passes_loop_on"] is None  # NaN and None as JSON null
    assert row["gap_rms_loop_off_pm"] == pytest.approx(b.gap_rms_loop_off_m * 1e12, rel=1e-15, abs=0)  # (as above)


def test_instrument_psd_table_and_preset_band(capsys):
    p = vc.chain_preset("esser2024")
    b = p.budget()
    code, out, _ = run(capsys, "instrument", "--preset", "esser2024")
    assert code == 0
    header, body = table(out)
    np.testing.assert_array_equal(column(header, body, "gap_psd_loop_off_m2_per_hz"), b.tip_sample_psd)
    np.testing.assert_array_equal(column(header, body, "cumulative_gap_loop_on_m"), b.cumulative_gap_loop_on_m)
    assert json.loads(meta(out)["band_hz"]) == [0.1, 5000.0]  # the source's band, from the preset
    assert b.loop_margins is None and "feedback on" not in meta(out)["verdict"]  # the design has no loop
    code, out, _ = run(capsys, "instrument", "--preset", "esser2024", "--loop-crossover-hz", 300, "--summary")
    header, body = table(out)
    on = vc.Instrument(p.instrument.chain, p.instrument.head_f0_hz, p.instrument.head_q,
                       vc.FeedbackLoop.integrator(300.0)).budget(p.floor, band_hz=p.band_hz, freq_range_hz=p.freq_range_hz)
    assert float(body[0][header.index("gap_rms_loop_on_pm")]) == on.gap_rms_loop_on_m * 1e12


def test_chain_presets_lists_every_comparison(capsys):
    code, out, _ = run(capsys, "chain-presets", "--format", "json")
    assert code == 0
    data = json.loads(out)
    cols = data["columns"]
    want = [(pid, c.id) for pid in vc.CHAIN_PRESETS for c in vc.chain_preset(pid).evaluate()]
    assert [(r[cols.index("preset")], r[cols.index("figure")]) for r in data["rows"]] == want
    esser = next(r for r in data["rows"] if r[cols.index("preset")] == "esser2024" and r[cols.index("figure")] == "gap_off")
    assert esser[cols.index("source_value")] == 3e-13 and esser[cols.index("agrees")] is None


def _deep(depth):
    d = {"kind": "spring_damper", "stiffness_n_per_m": 1e4}
    for _ in range(depth):
        d = {"kind": "parallel", "elements": [d]}
    return {"items": [d, {"kind": "rigid_mass", "mass_kg": 1.0}]}


@pytest.mark.parametrize(
    "content, expect",
    [
        ("not json", "not valid JSON"),
        ("[1, 2]", "not an object"),
        (b"\xff\xfe\x00", "not UTF-8"),
        ("[" * (MAX_DESIGN_DEPTH + 1) + "]" * (MAX_DESIGN_DEPTH + 1), "nests deeper"),
        (" " * (MAX_DESIGN_BYTES + 1), "larger than"),
        (json.dumps({"items": []}), "items"),
        (json.dumps({"items": [{"kind": "trampoline"}, {"kind": "rigid_mass", "mass_kg": 1}]}), "kind"),
        (json.dumps({"items": [{"kind": "spring_damper", "stiffness_n_per_m": -5}, {"kind": "rigid_mass", "mass_kg": 1}]}),
         "stiffness"),
        (json.dumps({"items": [{"kind": "spring_damper", "stiffness_n_per_m": 1e4}]}), "mass"),
        (json.dumps({"chain": {"items": [{"kind": "viton_oliva1992"}, {"kind": "rigid_mass", "mass_kg": 0.5}]},
                     "head_q": 0}), "head_q"),
        (json.dumps(_deep(10)), "nest"),
    ],
)
def test_bad_design_files_are_refused_by_name(capsys, tmp_path, content, expect):
    path = tmp_path / "bad.json"
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    code, out, err = run(capsys, "instrument", "--design", path, "--summary")
    assert code == 2 and out == "" and err.startswith("stm-vis: error:") and expect in err, err
    assert len(err) < 2000  # a named refusal, not an echo of the file


@pytest.mark.parametrize(
    "argv, flag",
    [
        (["instrument", "--preset", "oliva1998", "--band-hz", "100", "10"], "--band-hz"),
        (["instrument", "--preset", "oliva1998", "--freq-range-hz", "0", "10"], "--freq-range-hz"),
        (["instrument", "--preset", "oliva1998", "--head-q", "0"], "head_q"),
        (["instrument", "--preset", "oliva1998", "--head-f0", "nan"], "head_f0_hz"),
        (["instrument", "--preset", "oliva1998", "--target-pm", "-1"], "--target-pm"),
        (["instrument", "--preset", "oliva1998", "--piezo-q", "-3"], "piezo_q"),
        (["instrument", "--preset", "oliva1998", "--floor", "VC-Z"], "VC-Z"),
        (["instrument", "--preset", "binnig1982"], "--preset"),
        (["instrument", "--design", "/nonexistent/stm.json"], "cannot read"),
        (["loop", "--loop-crossover-hz", "-300"], "crossover_hz"),
        (["loop", "--delay-s", "2"], "delay_s"),
    ],
)
def test_bad_flags_are_refused_by_name(capsys, argv, flag):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == "" and flag in err, err


def test_help_lists_the_instrument_commands(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    text = capsys.readouterr().out
    for cmd in ("chain", "loop", "instrument", "chain-presets"):
        assert cmd in text
