"""Property-based fuzzing of the CSV parser: any input → a valid FloorSpectrum or DataFileError."""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vis_core.errors import DataFileError
from vis_core.floor import FloorSpectrum
from vis_core.spectrum_file import read_floor_spectrum

SETTINGS = settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _check(data, **kw):
    try:
        spec = read_floor_spectrum(data, **kw)
    except DataFileError:
        return
    assert isinstance(spec, FloorSpectrum)
    f, s = spec.freq_hz, spec.displacement_psd
    assert f.size >= 2 and np.all(np.isfinite(f)) and np.all(f > 0) and np.all(np.diff(f) > 0)
    assert np.all(np.isfinite(s)) and np.all(s >= 0)


@SETTINGS
@given(st.binary(max_size=400))
def test_any_bytes(data):
    _check(data)


@SETTINGS
@given(st.text(max_size=300))
def test_any_text(data):
    _check(data, unit="um/s")


_cell = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-10, 10**6).map(str),
    st.sampled_from(["", " ", "nan", "1e999", "-0", "1e-320", "abc", "1,2", "#", "\t"]),
)
_header = st.sampled_from([
    "frequency_Hz, velocity_um/s_rms", "frequency_Hz, acceleration_psd_g^2/Hz", "frequency_Hz, value",
    "f_Hz; displacement_nm^2/Hz", "# quantity: velocity; kind: psd; unit: (m/s)^2/Hz", "# unit: furlong", "",
])


@SETTINGS
@given(_header, st.lists(st.tuples(_cell, _cell), max_size=30), st.sampled_from([",", ";", "\t", " "]))
def test_csv_like(header, rows, sep):
    text = header + "\n" + "\n".join(f"{a}{sep}{b}" for a, b in rows)
    _check(text)
    _check(text.encode("utf-8"), max_bytes=200)


@SETTINGS
@given(st.lists(st.floats(1e-300, 1e300), min_size=2, max_size=20, unique=True), st.floats(0, 1e300))
def test_sorted_valid_numbers_always_parse_or_fail_cleanly(freqs, value):
    freqs = sorted(freqs)
    text = "frequency_Hz, acceleration_psd_g^2/Hz\n" + "".join(f"{f!r}, {value!r}\n" for f in freqs)
    _check(text)
