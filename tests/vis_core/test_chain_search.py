"""Design search inside a chain (vis_core.chain_search, vis_core.design_search(within=...)).

References: the plain stack search (vis_core.design_search) for a chain that is only the
stack, and per-candidate evaluations through other code paths (Chain.transmissibility_db,
vis_core.instrument_budget).
"""

import math

import numpy as np
import pytest

import vis_core as vc
from vis_core.chain_search import search_chain_element, stack_candidates
from vis_core.design_space import AttenuationRequirement, DesignLimits, GapNoiseRequirement
from vis_core.errors import StackValueError
from vis_core.feedback import FeedbackLoop, UnstableLoopError

VITON = vc.MATERIALS["viton_toroidal_oliva1992"]
LIMITS = DesignLimits(max_stages=5, n_plate_masses=8, plate_mass_range_kg=(0.02, 0.5), max_total_mass_kg=2.0)


def test_a_chain_that_is_only_the_stack_reproduces_the_plain_search():
    req = AttenuationRequirement(800.0, 120.0)
    plain = vc.design_search(VITON, req, LIMITS)
    inside = vc.design_search(VITON, req, LIMITS, within=(vc.Chain([vc.Stack.uniform(1, 0.1, 1e4)]), 0))
    assert len(inside) == len(plain)
    np.testing.assert_array_equal(inside.n_stages, plain.n_stages)
    np.testing.assert_allclose(inside.plate_mass_kg, plain.plate_mass_kg, rtol=1e-15)
    # above its modes |T| falls monotonically, so the worst point at and above 800 Hz is 800 Hz
    # itself, on both grids: the margins agree to the kernel's rounding (1e-9 dB)
    np.testing.assert_allclose(inside.margin_db, plain.margin_db, rtol=0, atol=1e-9)
    assert inside.best_index == plain.best_index
    np.testing.assert_array_equal(inside.passes, plain.passes)


def test_stack_on_an_air_table_is_scored_for_the_whole_chain():
    air, table, head = vc.PneumaticIsolator(1.5, 10), vc.Plate("granite_black", 0.1, 0.6, 0.45), vc.RigidMass(0.5)
    base = vc.Chain([air, table, vc.Stack.uniform(2, 0.1, 8.12e4, 3.5), head])
    req = GapNoiseRequirement("VC-C", 8000.0, 10.0, 0.2e-12)
    res = vc.design_search(VITON, req, LIMITS, within=(base, 2))
    assert res.position == 2 and res.base_chain is base
    # every candidate's margin is its whole chain's gap rms through another code path
    for i in (0, len(res) // 2, len(res) - 1):
        b = vc.instrument_budget(res.chain(i), "VC-C", 8000.0, 10.0)
        ours = 20 * math.log10(0.2e-12 / b.gap_rms_loop_off_m)
        assert res.margin_db[i] == pytest.approx(ours, abs=2e-3)  # two refined grids: ≲ 1e-4 in rms
    if res.best_index is not None:
        best = res.best_index
        lighter = res.passes & (res.total_mass_kg < res.total_mass_kg[best])
        assert not lighter.any()
        assert res.best_stack == res.stack(best)
        assert res.best_chain.n == 1 + res.n_stages[best]  # the table node + the stack's plates (head merged)


def test_search_any_element_and_the_loop_on_gap():
    base = vc.Chain([vc.PneumaticIsolator(1.5, 10), vc.RigidMass(100.0), vc.SpringDamper.viton_oliva1992(),
                     vc.RigidMass(0.5)])
    cands = [vc.PneumaticIsolator(f, 10) for f in (0.7, 1.5, 3.0, 6.0)]
    req = GapNoiseRequirement("VC-C", 8000.0, 10.0, 1e-12)
    off = search_chain_element(base, 0, cands, req)
    loop = FeedbackLoop.integrator(300.0)
    on = search_chain_element(base, 0, cands, req, loop=loop)
    assert np.all(on.margin_db > off.margin_db)  # the loop removes what lies below its bandwidth
    assert np.all(np.diff(off.margin_db) < 0)  # a softer table isolates more
    for i, c in enumerate(cands):
        b = vc.instrument_budget(on.chain(i), "VC-C", 8000.0, 10.0, loop)
        assert on.margin_db[i] == pytest.approx(20 * math.log10(1e-12 / b.gap_rms_loop_on_m), abs=2e-3)
    att = search_chain_element(base, -2, [vc.SpringDamper(k, 3.5) for k in (1e4, 8e4, 3e5)])
    for i in range(3):
        f = np.geomspace(800, 1e5, 2000)
        worst = att.chain(i).transmissibility_db(f).max()
        assert att.margin_db[i] == pytest.approx(-120.0 - worst, abs=1e-6)
    rec = att.to_records()
    assert len(rec) == 3 and set(rec[0]) >= {"candidate", "margin_db", "passes", "best"}
    # the requirement names the searched item as a person counts it: the floor's item is 1
    assert off.requirement.endswith("with item 1 searched")
    assert att.position == 2 and att.requirement.endswith("with item 3 searched")


def test_stack_candidates_follow_the_limits():
    cands = stack_candidates(VITON, DesignLimits(min_stages=2, max_stages=3, n_plate_masses=4, head_mass_kg=0.5))
    assert len(cands) == 8 and {c.n for c in cands} == {2, 3}
    assert all(c.masses[-1] == pytest.approx(c.masses[0] + 0.5) for c in cands)


def test_refusals_name_their_parameter():
    base = vc.Chain([vc.SpringDamper(1e4, 1.0), vc.RigidMass(1.0)])
    cases = [
        (lambda: search_chain_element(base, 5, [vc.SpringDamper(1e4)]), "position"),
        (lambda: search_chain_element(base, 0, []), "candidates"),
        (lambda: search_chain_element(base, 0, [vc.EddyCurrentDamper(1.0, 1e-4, 1e-3)]), "candidates[0]"),
        (lambda: search_chain_element(base, 0, ["a spring"]), "candidates[0]"),
        (lambda: search_chain_element(base, 0, [vc.SpringDamper(1e4)], "120 dB"), "requirement"),
        (lambda: search_chain_element(base, 0, [vc.SpringDamper(1e4)], loop=FeedbackLoop.integrator(300)), "loop"),
        (lambda: vc.design_search(VITON, within=base), "within"),
        (lambda: search_chain_element("chain", 0, [vc.SpringDamper(1e4)]), "chain"),
    ]
    for call, param in cases:
        with pytest.raises(StackValueError) as err:
            call()
        assert err.value.parameter == param
    with pytest.raises(UnstableLoopError):
        search_chain_element(base, 0, [vc.SpringDamper(1e4)], GapNoiseRequirement(), loop=FeedbackLoop.integrator(10e3))
