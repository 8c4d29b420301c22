"""What keeps a shared server light: changes that leave the slow views as drawn cost no slow
step, a closed session ends its pending draws, and closed sessions give their memory back."""

import asyncio
import gc

import pytest

from app import memory


def test_surface_and_trend_are_current_after_k_or_target_changes(dash):
    s = dash.state
    assert dash.surface.is_current(s) and dash.peaks.is_current(s)  # drawn at once without a server
    s.submit(stiffness=s.stiffness * 2)  # K is the surface's swept axis and the trend's
    assert dash.surface.is_current(s) and dash.peaks.is_current(s)
    s.submit(target_db=-150.0)
    assert dash.surface.is_current(s) and dash.peaks.is_current(s)
    dash.surface._key = None  # as if the surface had not been drawn for this design yet
    assert not dash.surface.is_current(s)


@pytest.mark.parametrize("change", [{"mass": 0.05}, {"damping": 9.0}, {"n": 7}, {"k_range": (10.0, 1e4)}])
def test_changes_that_move_the_surface_or_trend_are_not_current(state, change):
    from app.views.peaks import PeaksView
    from app.views.surface import SurfaceView

    surface, peaks = SurfaceView(state, on_pick_k=lambda k: None), PeaksView(state)
    surface.update(state), surface.update_ridge(state), peaks.update(state)
    assert surface.is_current(state) and peaks.is_current(state)
    state.submit(**change)
    assert not (surface.is_current(state) and peaks.is_current(state))


def test_cleanup_ends_draws_whose_tick_will_never_run(dash):
    # A session closed between scheduling a draw and its tick never runs the tick; the waiting
    # coroutine (and through it the whole session) would otherwise be kept alive.
    async def scenario():
        done = asyncio.get_running_loop().create_future()
        dash._ticks.add(done)
        dash.cleanup()
        await asyncio.wait_for(done, 1.0)  # 1 s: it is resolved synchronously by cleanup()
        return done.done()

    assert asyncio.run(scenario())


def test_collect_soon_schedules_one_collection_for_sessions_closed_together(monkeypatch):
    calls = []
    monkeypatch.setattr(memory, "collect_now", lambda: calls.append(1) or memory.__dict__.update(_pending=None))
    monkeypatch.setattr(memory, "_pending", None)

    async def scenario():
        for _ in range(5):  # five sessions discarded in the same sweep
            memory.collect_soon(delay_s=0.01)
        await asyncio.sleep(0.2)  # >> 0.01 s: the collection has run

    asyncio.run(scenario())
    assert calls == [1]


def test_collect_soon_without_a_server_loop_does_nothing(monkeypatch):
    monkeypatch.setattr(memory, "_pending", None)
    memory.collect_soon()
    assert memory._pending is None


def test_collect_now_frees_cyclic_garbage():
    class Node:
        pass

    a, b = Node(), Node()
    a.other, b.other = b, a  # a reference cycle: only the cyclic collector frees it
    del a, b
    info = memory.collect_now()
    assert info["objects"] >= 2 and info["seconds"] >= 0
    assert gc.isenabled()
