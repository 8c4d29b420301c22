"""The update pipeline: coalescing, cancellation, fairness across sessions, ordering, paint waits.

The scheduler runs here on a real asyncio loop with a stand-in document (its next-tick callbacks
run on the loop, as Bokeh's do) and stand-in views whose computations can be held back, so each
test controls exactly when work finishes.
"""

from __future__ import annotations

import asyncio
import contextlib
import threading
import time

import pytest

from stm_vis_app import scheduler as sch
from stm_vis_app.scheduler import PoolClosed, SessionScheduler, WorkerPool
from stm_vis_app.session_state import Reads, SessionState, UndeclaredRead


@pytest.fixture(autouse=True)
def no_paint_reports(monkeypatch):
    """Stand-in documents never report painting: wait 10 ms for them, not a second."""
    monkeypatch.setattr(sch, "PAINT_WAIT_S", 0.01)


class LoopDoc:
    """Stands in for a served Bokeh Document: next-tick callbacks run on the running loop."""

    session_context = object()

    def add_next_tick_callback(self, cb):
        loop = asyncio.get_running_loop()
        if asyncio.iscoroutinefunction(cb):
            loop.create_task(cb())
        else:
            loop.call_soon(cb)


class Gate:
    """Computations wait here until released (they run in pool threads)."""

    def __init__(self):
        self.event = threading.Event()
        self.calls: list = []

    def compute(self, inputs):
        self.calls.append(inputs)
        if not self.event.wait(10):
            raise TimeoutError("gate never opened")
        return inputs


def make_view(name, stage, reads=("design.n",), gate: Gate | None = None, order=50, log=None):
    cls_attrs = dict(name=name, tab=None, stage=stage, reads=reads, order=order,
                     inputs=staticmethod(lambda s: s.design.n),
                     compute=staticmethod(gate.compute) if gate else staticmethod(lambda inp: inp))

    class V:
        locals().update(cls_attrs)

        def __init__(self):
            self.drawn = []

        def draw(self, result):
            self.drawn.append(result)
            if log is not None:
                log.append((name, result))

        def close(self):
            pass

    V.__name__ = f"View_{name}"
    return V()


def served(*views, pool=None, log=None):
    state = SessionState()
    statuses = []
    s = SessionScheduler(state, doc=LoopDoc(), worker_pool=pool or WorkerPool(threads=2),
                         on_status=lambda: statuses.append(1), hold=lambda doc: contextlib.nullcontext())
    for v in views:
        s.add_view(v)
    s.statuses = statuses
    return state, s


async def settle(s: SessionScheduler, timeout=10.0):
    t0 = time.monotonic()
    while (s._running or s.busy) and time.monotonic() - t0 < timeout:
        await asyncio.sleep(0.005)
    assert not s.busy, "the views never caught up"


def run(coro):
    return asyncio.run(asyncio.wait_for(coro, 30))


def test_only_the_newest_design_is_computed():
    async def scenario():
        gate = Gate()
        view = make_view("slow", 1, gate=gate)
        state, s = served(make_view("fast", 0), view)
        s.start()
        await settle_until(lambda: gate.calls, "the first computation never started")
        for n in range(2, 12):  # ten changes while the first computation runs
            state.design.submit(n=n)
            await asyncio.sleep(0)
        gate.event.set()
        await settle(s)
        return gate.calls, view.drawn, s

    calls, drawn, s = run(scenario())
    # the running computation (n = 6, the start) finished; the next one took the newest design only
    assert calls == [6, 11], calls
    assert drawn == [6, 11]
    assert s.complete == s.revision == 10


async def settle_until(cond, what, timeout=10.0):
    t0 = time.monotonic()
    while not cond():
        if time.monotonic() - t0 > timeout:
            raise AssertionError(what)
        await asyncio.sleep(0.005)


def test_a_view_whose_inputs_did_not_change_is_current_without_work():
    async def scenario():
        calls = []
        view = make_view("n-only", 1, reads=("design.n",))
        type(view).compute = staticmethod(lambda inp: calls.append(inp) or inp)
        state, s = served(view)
        s.start()
        await settle(s)
        state.design.submit(stiffness=1e3)  # not read by the view
        await settle(s)
        state.view.submit(target_db=-90)  # not read either
        await settle(s)
        return calls, s

    calls, s = run(scenario())
    assert calls == [6] and s.slots["n-only"].drawn_revision == s.revision == 2


def test_stages_are_drawn_in_order_one_message_each():
    async def scenario():
        log = []
        views = [make_view("surface", 2, log=log), make_view("trend", 1, log=log, order=2),
                 make_view("map", 1, log=log, order=1), make_view("bode", 0, log=log)]
        state, s = served(*views)
        s.start()
        await settle(s)
        log.clear()
        seq0 = s.seq_sent
        state.design.submit(n=7)
        await settle(s)
        return log, s.seq_sent - seq0

    log, messages = run(scenario())
    assert [name for name, _ in log] == ["bode", "map", "trend", "surface"]
    assert messages == 3  # stage 0, stage 1 (map and trend together), stage 2


def test_the_key_strip_and_the_bode_markers_arrive_in_the_bode_views_message():
    # The real views, served: every message that draws the Bode curves also draws the key strip
    # and the markers, for the same design (a stage later, the strip showed the previous
    # design's numbers beside the new curves), also for the changes that arrive while a slower
    # stage computes (they are drawn from _while_waiting).
    from stm_vis_app.page import Page
    from stm_vis_app.views import registry

    stages = {cls.name: cls.stage for cls in registry.views()}
    assert stages["keys"] == stages["markers"] == stages["bode"] == 0

    page = Page()  # builds the views; its own scheduler (no server) is replaced by a served one
    page.scheduler.close()
    messages: list[dict] = []

    @contextlib.contextmanager
    def one_message(doc):
        messages.append({})
        yield
        msg = messages[-1]
        msg["stacks"] = {name: s.slots[name].drawn_inputs.stack for name in msg if name != "stacks"}

    s = SessionScheduler(page.state, doc=LoopDoc(), worker_pool=WorkerPool(threads=2), hold=one_message)
    s.active_tab = "design"
    for name in ("bode", "keys", "markers"):
        view = page.views[name]
        draw = view.draw
        view.draw = lambda result, draw=draw, name=name: (messages[-1].__setitem__(name, True), draw(result))
        s.add_view(view)
    gate = Gate()
    s.add_view(make_view("slow", 1, reads=("design",), gate=gate))

    async def scenario():
        s.start()
        await settle_until(lambda: gate.calls, "the slow stage never started")
        for n in (7, 8):  # while the slow stage computes: drawn from _while_waiting
            page.state.design.submit(n=n)
            await settle_until(lambda: any(m.get("stacks", {}).get("bode", None) is not None
                                           and m["stacks"]["bode"].n == n for m in messages), f"n = {n} never drawn")
        page.state.design.submit(stiffness=5e4)
        gate.event.set()
        await settle(s)

    try:
        run(scenario())
        drawn_bode = [m for m in messages if "bode" in m]
        assert len(drawn_bode) >= 4  # the first design, n = 7, n = 8, the new K
        for m in drawn_bode:
            assert {"keys", "markers"} <= set(m), m
            assert m["stacks"]["keys"] == m["stacks"]["markers"] == m["stacks"]["bode"], m
        assert not any(("keys" in m or "markers" in m) and "bode" not in m for m in messages)
        final = page.state.design.stack
        assert final.n == 8 and final.stiffnesses[0] == 5e4
        assert s.slots["keys"].drawn_inputs.stack == final
        assert page.views["keys"].drawn["raw"].first_resonance_hz == pytest.approx(
            float(__import__("vis_core").natural_frequencies(final)[0]), rel=1e-12)  # the same solver: exact
    finally:
        s.close()
        page.close()


def test_a_new_change_gets_its_bode_before_older_slow_views_finish():
    async def scenario():
        log = []
        gate = Gate()
        state, s = served(make_view("bode", 0, log=log), make_view("surface", 2, gate=gate, log=log))
        s.start()
        await settle_until(lambda: gate.calls, "surface never started")
        state.design.submit(n=9)  # while the surface of n = 6 computes
        await settle_until(lambda: ("bode", 9) in log, "the new Bode view was not drawn")
        surface_drawn_before = [x for x in log if x[0] == "surface"]
        gate.event.set()
        await settle(s)
        return log, surface_drawn_before

    log, before = run(scenario())
    assert before == []  # the new Bode view did not wait for the old surface
    assert log.index(("bode", 9)) < log.index(("surface", 6)) < log.index(("surface", 9))


def test_closing_a_session_drops_its_queued_work():
    async def scenario():
        pool = WorkerPool(threads=1)
        gate = Gate()
        blocker_state, blocker = served(make_view("blocker", 1, gate=gate), pool=pool)
        blocker.start()
        await settle_until(lambda: gate.calls, "blocker never started")
        state, s = served(make_view("mine", 1), pool=pool)
        s.start()
        await settle_until(lambda: pool.queued == 1, "my job was not queued")
        s.close()
        queued_after = pool.queued
        gate.event.set()
        await settle(blocker)
        await asyncio.sleep(0.05)
        return queued_after, s, pool

    queued, s, pool = run(scenario())
    assert queued == 0 and pool.running == 0
    assert s.slots["mine"].view.drawn == []  # nothing drawn for a closed session


def test_the_pool_is_fair_across_sessions_and_puts_stage_0_first():
    async def scenario():
        pool = WorkerPool(threads=1)
        gate = threading.Event()
        order = []
        first = pool.submit("A", 1, gate.wait, 10)
        await asyncio.sleep(0.01)
        futures = [pool.submit("A", 1, order.append, f"A{i}") for i in range(4)]
        futures += [pool.submit("B", 1, order.append, "B0"), pool.submit("C", 1, order.append, "C0"),
                    pool.submit("C", 0, order.append, "C-bode")]
        gate.set()
        await asyncio.gather(first, *futures)
        return order

    order = run(scenario())
    assert order[0] == "C-bode"  # a first result jumps the queue
    assert order[1:4] == ["A0", "B0", "C0"]  # then one job per session in turn: A's flood waits its turn
    assert order[4:] == ["A1", "A2", "A3"]


def test_cancel_owner_fails_its_queued_futures():
    async def scenario():
        pool = WorkerPool(threads=1)
        gate = threading.Event()
        running = pool.submit("A", 1, gate.wait, 10)
        await asyncio.sleep(0.01)
        queued = pool.submit("B", 1, lambda: "never")
        assert pool.cancel_owner("B") == 1
        gate.set()
        await running
        with pytest.raises(PoolClosed):
            await queued

    run(scenario())


def test_a_heavier_message_waits_for_the_paint_of_the_previous_one(monkeypatch):
    monkeypatch.setattr(sch, "PAINT_WAIT_S", 5.0)

    async def scenario():
        log = []
        state, s = served(make_view("bode", 0, log=log), make_view("surface", 2, log=log))
        s.start()
        await settle_until(lambda: ("bode", 6) in log, "no bode")
        await asyncio.sleep(0.2)
        waited = [x for x in log if x[0] == "surface"]
        s.painted(s.seq_sent)  # the page reports that it painted the Bode message
        await settle(s)
        return waited, log

    waited, log = run(scenario())
    assert waited == []  # held back while the page had not painted
    assert ("surface", 6) in log


def test_only_a_message_that_a_later_stage_waits_for_asks_for_a_paint_report(monkeypatch):
    # Each report is a websocket message the server parses against the whole document: the page
    # is asked (seq_asked) only for a message that is followed by a later stage of the same pass.
    monkeypatch.setattr(sch, "PAINT_WAIT_S", 5.0)

    async def scenario():
        log = []
        keys = make_view("keys", 1, log=log, reads=("design.mass",))
        type(keys).inputs = staticmethod(lambda r: r.design.mass)
        views = [make_view("bode", 0, log=log), keys, make_view("surface", 2, log=log)]
        state, s = served(*views)
        asked = []
        s.on_status = lambda: asked.append((s.seq_sent, s.seq_asked))
        s.start()
        for n in range(3):  # answer every request at once, as a page does two frames later
            await settle_until(lambda: s.seq_painted < s.seq_asked or not (s._running or s.busy), "stuck")
            s.painted(s.seq_asked)
        await settle(s)
        first_pass = list(asked)
        asked.clear()
        state.design.submit(mass=2.0)  # only the stage-1 view reads the mass: one message, nothing after it
        await settle(s)
        return first_pass, asked, s

    first_pass, mass_only, s = run(scenario())
    sent = [(seq, ask) for seq, ask in first_pass if seq]
    assert sent[:3] == [(1, 1), (2, 2), (3, 2)]  # bode and keys ask (a later stage follows), the surface does not
    assert s.seq_sent == 4 and {ask for _, ask in mass_only} == {2}  # the lone stage-1 message asks nothing
    assert s.seq_painted == 2


def test_a_page_that_never_reports_is_waited_for_at_most_the_limit(monkeypatch):
    monkeypatch.setattr(sch, "PAINT_WAIT_S", 0.05)

    async def scenario():
        log = []
        state, s = served(make_view("bode", 0, log=log), make_view("surface", 2, log=log))
        t0 = time.monotonic()
        s.start()
        await settle(s)
        return time.monotonic() - t0, log

    seconds, log = run(scenario())
    assert ("surface", 6) in log and seconds < 2.0


def test_reads_let_a_view_see_only_what_it_declared():
    snap = SessionState().snapshot()
    r = Reads(snap, ("design.n", "view"))
    assert r.design.n == 6 and r.view.target_db == -120.0
    with pytest.raises(UndeclaredRead):
        r.design.mass
    with pytest.raises(UndeclaredRead):
        r.floor
    with pytest.raises(UndeclaredRead):
        r.design.stack  # the stack needs the whole design (or "design.stack")
    assert Reads(snap, ("design.stack",)).design.stack == snap.stack


def test_every_registered_view_reads_only_what_it_declares():
    from stm_vis_app.views import registry

    snap = SessionState().snapshot()
    for cls in registry.views():
        hash(cls.inputs(Reads(snap, cls.reads)))  # raises UndeclaredRead if not; inputs are hashable


# -- drags: coarse while a slider is dragged, refined when it is released --------------------------

def drag_view(name, stage, log=None, calls=None):
    """A stand-in for the K sweeps: its drag inputs are a coarser version of its inputs."""
    view = make_view(name, stage, log=log)
    cls = type(view)
    cls.drag_inputs = staticmethod(lambda n: ("coarse", n))
    if calls is not None:
        cls.compute = staticmethod(lambda inp: calls.append(inp) or inp)
    return view


def test_a_drag_computes_coarse_and_is_refined_on_release():
    async def scenario():
        log, calls = [], []
        state, s = served(make_view("bode", 0, log=log), drag_view("ridge", 1, log=log, calls=calls))
        s.start()
        await settle(s)
        calls.clear()
        for n in (7, 8, 9):  # three steps of a drag, each waited for
            s.drag_step()
            state.design.submit(n=n)
            await settle_until(lambda n=n: s.slots["ridge"].drawn_inputs == ("coarse", n) and not s._running,
                               "no coarse draw")
        busy_while_dragging = s.busy
        complete_while_dragging = s.complete
        s.drag_end()
        await settle(s)
        return calls, log, s, busy_while_dragging, complete_while_dragging

    calls, log, s, busy, complete = run(scenario())
    # each step of the drag computed the coarse inputs; the release computed the full grid once
    assert calls == [("coarse", 7), ("coarse", 8), ("coarse", 9), 9], calls
    assert ("bode", 9) in log  # the Bode view is never coarse: it has no drag inputs
    # a coarse draw is not complete: the status said busy until the refinement was drawn
    assert busy and complete == 0
    assert not s.busy and s.complete == s.revision == 3 and not s.slots["ridge"].coarse


def test_a_drag_step_without_a_new_design_recomputes_nothing():
    async def scenario():
        calls = []
        state, s = served(drag_view("ridge", 1, calls=calls))
        s.start()
        await settle(s)
        s.drag_step()  # a step that changes nothing (or is refused): what is drawn stays current
        state.view.submit(target_db=-90)  # not read by the view
        await settle(s)
        s.drag_end()
        await settle(s)
        return calls, s

    calls, s = run(scenario())
    assert calls == [6] and s.complete == s.revision == 1


def test_a_drag_whose_release_is_never_heard_is_refined_after_the_idle_time(monkeypatch):
    # holoviz/panel#2675: after the server set a slider's value, a release at the old value sends
    # no value_throttled; the drag then ends DRAG_IDLE_S after its last step.
    monkeypatch.setattr(sch, "DRAG_IDLE_S", 0.1)

    async def scenario():
        calls = []
        state, s = served(drag_view("ridge", 1, calls=calls))
        s.start()
        await settle(s)
        t0 = time.monotonic()
        s.drag_step()
        state.design.submit(n=8)
        await settle(s)  # no drag_end(): the timer ends the drag
        return calls, s, time.monotonic() - t0

    calls, s, seconds = run(scenario())
    assert calls == [6, ("coarse", 8), 8] and not s.dragging
    assert seconds >= 0.1 and s.complete == s.revision  # refined only once the idle time passed


def test_watch_drags_tells_a_drag_from_a_release_and_from_the_server_mirroring_a_value():
    import panel as pn
    import param

    from stm_vis_app.bindings import Binding

    class Recorder:
        def __init__(self):
            self.events = []

        def drag_step(self):
            self.events.append("step")

        def drag_end(self):
            self.events.append("end")

    store = {"x": 1.0}
    slider = pn.widgets.FloatSlider(start=0, end=10, value=1.0)
    binding = Binding(slider, lambda v: store.update(x=v) or True, lambda: store["x"])
    rec = Recorder()
    watchers = sch.watch_drags(rec, [binding])
    slider.value = 2.0  # what the browser sends for a step of a drag: value, not value_throttled
    slider.value = 3.0
    with param.edit_constant(slider):  # the release: value_throttled
        slider.value_throttled = 3.0
    assert rec.events == ["step", "step", "end"] and store["x"] == 3.0
    rec.events.clear()
    with param.edit_constant(slider):  # a key press: both in one message, so no drag at all
        slider.param.update(value=4.0, value_throttled=4.0)
    assert rec.events == ["end"]
    rec.events.clear()
    store["x"] = 7.0
    binding.sync()  # the server mirrors the state into the widget: no drag
    assert slider.value == 7.0 and rec.events == []
    sch.unwatch_drags(watchers)
    slider.value = 8.0
    assert rec.events == []
