"""Bad input at the public boundary: a ValueError naming the parameter, the value and what is valid."""

import numpy as np
import pytest

import vis_core as vc
from vis_core.errors import GridTooLargeError, StackValueError
from vis_core.validation import MAX_GRID_POINTS

GOOD = vc.Stack.uniform(3, 0.03, 8.1e4, 5.0)


@pytest.mark.parametrize(
    "kwargs,param",
    [
        ({"n": 0}, "n"), ({"n": -2}, "n"), ({"n": 2.5}, "n"), ({"n": "3"}, "n"), ({"n": True}, "n"),
        ({"n": float("nan")}, "n"), ({"mass": 0.0}, "mass"), ({"mass": -1.0}, "mass"),
        ({"stiffness": 0.0}, "stiffness"), ({"stiffness": -5.0}, "stiffness"),
        ({"damping": -0.1}, "damping"), ({"loss_factor": -0.01}, "loss_factor"),
        ({"mass": float("nan")}, "mass"), ({"stiffness": float("inf")}, "stiffness"),
        ({"damping": float("nan")}, "damping"), ({"mass": "heavy"}, "mass"),
    ],
)
def test_uniform_rejects(kwargs, param):
    args = {"n": 3, "mass": 0.03, "stiffness": 8.1e4, "damping": 5.0, "loss_factor": 0.0} | kwargs
    with pytest.raises(StackValueError) as info:
        vc.Stack.uniform(**args)
    err = info.value
    assert isinstance(err, ValueError)
    assert err.parameter == param
    assert str(err).startswith(f"{param}=")
    assert "invalid" in str(err) and err.valid in str(err)


@pytest.mark.parametrize(
    "masses,k,c,eta,param",
    [
        ([0.1, 0.2], [1e4, 1e4, 1e4], 1.0, None, "stiffnesses"),
        ([0.1, 0.2], 1e4, [1.0], None, "dampings"),
        ([0.1, 0.2], 1e4, 1.0, [0.1, 0.1, 0.1], "loss_factors"),
        ([], 1e4, 1.0, None, "masses"),
        ([0.1, -0.2], 1e4, 1.0, None, "masses"),
        ([0.1, np.nan], 1e4, 1.0, None, "masses"),
        ([0.1, 0.2], [1e4, 0.0], 1.0, None, "stiffnesses"),
        ([0.1, 0.2], 1e4, [1.0, -1.0], None, "dampings"),
        ([0.1, 0.2], 1e4, 1.0, [0.0, np.inf], "loss_factors"),
        ([[0.1, 0.2]], 1e4, 1.0, None, "masses"),
    ],
)
def test_stack_rejects(masses, k, c, eta, param):
    with pytest.raises(StackValueError) as info:
        vc.Stack(masses, k, c, eta)
    assert info.value.parameter == param


def test_length_mismatch_message_says_how_many():
    with pytest.raises(StackValueError, match="2 values, one per stage"):
        vc.Stack([0.1, 0.2], [1e4, 1e4, 1e4], 1.0)


@pytest.mark.parametrize("freqs", [[0.0, 1.0], [-1.0], [np.nan], [np.inf], [], [[1.0, 2.0]], "abc"])
def test_frequencies_rejected(freqs):
    for fn in (vc.transmissibility, vc.transmissibility_db, vc.phase_deg, vc.frequency_response):
        with pytest.raises(StackValueError) as info:
            fn(GOOD, freqs)
        assert info.value.parameter == "freq_hz"


@pytest.mark.parametrize("stage", [3, -4, 1.0, "top", True])
def test_stage_rejected(stage):
    with pytest.raises(StackValueError) as info:
        vc.transmissibility(GOOD, [1.0], stage=stage)
    assert info.value.parameter == "stage"


def test_not_a_stack():
    with pytest.raises(StackValueError) as info:
        vc.transmissibility({"n": 3}, [1.0])
    assert info.value.parameter == "stack"


def test_surface_inputs_and_grid_limit():
    with pytest.raises(StackValueError) as info:
        vc.surface_db(GOOD, [1.0, -1.0], [1.0])
    assert info.value.parameter == "stiffness"
    big = int(np.sqrt(MAX_GRID_POINTS)) + 10
    with pytest.raises(GridTooLargeError) as info:
        vc.surface_db(GOOD, np.ones(big), np.ones(big))
    assert "MAX_GRID_POINTS" in str(info.value)


def test_isolation_and_peaks_inputs():
    for bad in (0.0, 10.0, np.nan, "x"):
        with pytest.raises(StackValueError) as info:
            vc.isolation_frequency(GOOD, bad)
        assert info.value.parameter == "target_db"
    with pytest.raises(StackValueError):
        vc.main_peak_frequencies(GOOD, [0.0])
    with pytest.raises(StackValueError):
        vc.head_resonance_requirement(GOOD, -120, factor=0)
    with pytest.raises(StackValueError):
        vc.required_attenuation_db(0.0, 1e-12)
    with pytest.raises(StackValueError):
        vc.responses_for_n([4, 0], 0.03, 8.1e4, 5.0, [1.0])
    with pytest.raises(StackValueError):
        vc.fit_power_law([1.0, 2.0], [1.0])


def test_unknown_case():
    with pytest.raises(StackValueError, match="fig2"):
        vc.paper_case("fig99")


def test_stack_is_immutable_and_round_trips():
    with pytest.raises(ValueError):
        GOOD.masses[0] = 1.0  # read-only array
    assert vc.Stack.from_dict(GOOD.to_dict()) == GOOD
    with pytest.raises(StackValueError):
        vc.Stack.from_dict({"masses_kg": [1.0]})
    with pytest.raises(StackValueError):
        GOOD.replace(colour="red")


# -- numbers that are not numbers, and limits every entry point applies ----------------------
@pytest.mark.parametrize(
    "args,param",
    [
        (([0.1], True, 1.0), "stiffnesses"),  # True is not 1 N/m
        (([True], 1e4, 1.0), "masses"),
        (([0.1], 1e4, False), "dampings"),
        (([0.1, 0.2], [1e4, True], 1.0), "stiffnesses"),
        (([0.1], 1e4, 1.0, np.array([True])), "loss_factors"),
        (([0.1], "1e4", 1.0), "stiffnesses"),  # a text is not a number either
    ],
)
def test_bools_and_texts_are_refused_where_a_number_is_expected(args, param):
    with pytest.raises(StackValueError) as info:
        vc.Stack(*args)
    assert info.value.parameter == param and "True/False" in info.value.valid


def test_bools_are_refused_at_every_entry_point():
    for call, param in (
        (lambda: vc.Stack.uniform(3, True, 8.1e4), "mass"),
        (lambda: vc.transmissibility(GOOD, [True, 2.0]), "freq_hz"),
        (lambda: vc.surface_db(GOOD, [1e3, True], [1.0]), "stiffness"),
        (lambda: vc.main_peak_frequencies(GOOD, True), "stiffness"),
        (lambda: vc.fit_power_law([1.0, 2.0], [True, 2.0]), "freq_hz"),
        (lambda: vc.Rubber(True), "stiffness"),
        (lambda: vc.RubberProperties(8.1e4, True), "damping"),
    ):
        with pytest.raises(StackValueError) as info:
            call()
        assert info.value.parameter == param


def test_stiffness_cap_applies_to_sweeps_too():
    for call in (
        lambda: vc.surface_db(GOOD, [1e3, 2e12], [1.0]),
        lambda: vc.main_peak_frequencies(GOOD, [1e3, 2e12]),
        lambda: vc.peak_trend(GOOD, [1e3, 2e12], [1.0]),
    ):
        with pytest.raises(StackValueError) as info:
            call()
        assert info.value.parameter == "stiffness" and "1×10¹²" in info.value.valid


def test_fit_power_law_names_what_is_wrong():
    import warnings

    k = np.array([1e2, 1e3, 1e4])
    cases = [
        ((k, [1.0, np.inf, 3.0]), "freq_hz", "inf"),  # was silently dropped
        (([1e2, np.inf, 1e4], [1.0, 2.0, 3.0]), "stiffness", "finite"),
        (([1e3, 1e3, 1e3], [1.0, 2.0, 3.0]), "stiffness", "different"),  # was r² = 0 with a warning
        ((["a", "b"], [1.0, 2.0]), "stiffness", "real numbers"),  # was numpy's own ValueError
        ((k, ["1", "2", "3"]), "freq_hz", "real numbers"),
        ((k, [1.0, -2.0, 3.0]), "freq_hz", "> 0"),
        ((k, [np.nan, np.nan, 3.0]), "freq_hz", "at least two"),
    ]
    for (kk, ff), param, needle in cases:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # no numpy warning on the way to the error
            with pytest.raises(StackValueError) as info:
                vc.fit_power_law(kk, ff)
        assert info.value.parameter == param and needle in info.value.valid, (kk, ff, info.value)
