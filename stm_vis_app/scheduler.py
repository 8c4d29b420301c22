"""The update pipeline: one scheduler per session, one bounded, fair pool per worker process.

How a change becomes a redraw (docs/ARCHITECTURE.md has the picture):

1. A widget submits to a state part; the accepted change reaches :meth:`SessionScheduler.invalidate`
   as a set of ``"part.field"`` names. The revision advances and a :class:`Snapshot` is taken.
2. Every view that is *due* (its tab is open, or it is always visible) and declared one of the
   changed names recomputes its ``inputs``; equal inputs mean the view is current, different
   inputs mark it stale.
3. The session's runner (one coroutine, without the document lock) takes the newest snapshot and
   works through the stages: stage 0 (the Bode view) first, whenever it is stale; then the other
   stages in order, each for the newest snapshot at the time it starts. A stage's computations
   are one job in the :class:`WorkerPool`; its draws run in one locked tick under one document
   hold, so each stage is one websocket message, and the status element advances in it.
4. Before a stage after the first is sent, the runner waits until the page has painted the
   previous message (the status element reports it after two animation frames: ``painted``),
   so a heavy message (the WebGL surface) never lands in front of a light one's paint; a page
   that cannot report (hidden, or a client without JavaScript) is waited for at most
   :data:`PAINT_WAIT_S`. Only a message that a later stage will wait for asks the page to
   report (``seq_asked``); the last message of a pass does not, so the page answers nothing
   for it (each answer is a websocket message that the server parses against the document).

Stale work: a stage not yet started always takes the newest snapshot, so an intermediate design
is never computed; a computation already running finishes and is drawn (it shows the user a
design they asked for and keeps a long drag from starving the slower views), and the next pass
takes the newest. A session's queued jobs are dropped when it closes.

Drags (:meth:`SessionScheduler.drag_step`, :meth:`SessionScheduler.drag_end`): while a slider is
being dragged (the browser sent its ``value`` but not yet its ``value_throttled``), a view with
``drag_inputs`` (the K sweeps: map and ridge, peak trend, 3D surface) is computed on a coarser
grid, and refined to its full grid when the drag ends: on the release, or after
:data:`DRAG_IDLE_S` without a step (a release the server never hears, holoviz/panel#2675). A view
drawn coarse is not *complete*: ``complete`` counts full-resolution draws only, so the status says
busy until the refinement is drawn.

The pool (:class:`WorkerPool`): ``STM_VIS_POOL_THREADS`` threads (2) for view computations,
shared by every session of the process; jobs wait in per-session queues and are started by
priority (stage 0 first), then round robin over sessions, so one session's flood cannot starve
another. Searches have their own bounded lane (:meth:`WorkerPool.try_start_search`).
"""

from __future__ import annotations

import asyncio
import logging
import os
import threading
import time
from collections import OrderedDict, deque
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

from bokeh.document import Document, without_document_lock

from stm_vis_app.session_state import Reads, SessionState, Snapshot, reads_match

log = logging.getLogger("stm_vis.app")

def _int_env(name: str, default: int, lo: int, hi: int) -> int:
    try:
        value = int(os.environ.get(name, default))
    except ValueError:
        return default
    return value if lo <= value <= hi else default


def _float_env(name: str, default: float, lo: float, hi: float) -> float:
    try:
        value = float(os.environ.get(name, default))
    except ValueError:
        return default
    return value if lo <= value <= hi else default


#: A page that has not reported painting the previous message is waited for at most this long [s]
#: (``STM_VIS_PAINT_WAIT_S``; 0 sends every stage as soon as it is computed: ordering alone, which
#: benchmarks/bench_latency.py --paint-wait 0 measures against the default).
PAINT_WAIT_S = _float_env("STM_VIS_PAINT_WAIT_S", 1.0, 0.0, 10.0)


#: A drag with no step for this long [s] counts as released (``STM_VIS_DRAG_IDLE_S``).
DRAG_IDLE_S = _float_env("STM_VIS_DRAG_IDLE_S", 1.5, 0.05, 10.0)


#: View-computation threads per worker process (numpy releases the GIL in the sweeps).
POOL_THREADS = _int_env("STM_VIS_POOL_THREADS", 2, 1, 16)
#: Design searches running at once per worker process; more are refused with "busy, try again".
MAX_SEARCHES = _int_env("STM_VIS_MAX_SEARCHES", 2, 1, 16)


class PoolClosed(RuntimeError):
    """The job was dropped: its session ended."""


@dataclass
class _Job:
    owner: Any
    priority: int
    fn: Callable
    args: tuple
    future: asyncio.Future
    queued_at: float = field(default_factory=time.perf_counter)


class WorkerPool:
    """Bounded, fair thread pool of one worker process (create it on the event loop's thread)."""

    def __init__(self, threads: int = POOL_THREADS, max_searches: int = MAX_SEARCHES):
        self.threads = threads
        self.max_searches = max_searches
        self._executor = ThreadPoolExecutor(max_workers=threads, thread_name_prefix="stm-vis-view")
        self._queues: dict[int, OrderedDict[Any, deque[_Job]]] = {}
        self._running = 0
        self.searches: set = set()
        self._search_lock = threading.Lock()
        self.completed = 0

    # -- view computations --------------------------------------------------------------------------
    def submit(self, owner, priority: int, fn: Callable, *args) -> asyncio.Future:
        """Run ``fn(*args)`` in a pool thread; the future resolves on the event loop."""
        loop = asyncio.get_running_loop()
        job = _Job(owner, priority, fn, args, loop.create_future())
        self._queues.setdefault(priority, OrderedDict()).setdefault(owner, deque()).append(job)
        self._dispatch()
        return job.future

    def _next_job(self) -> _Job | None:
        for priority in sorted(self._queues):
            owners = self._queues[priority]
            while owners:
                owner, jobs = next(iter(owners.items()))
                job = jobs.popleft()
                owners.pop(owner)
                if jobs:  # round robin: this owner's next job goes behind the other owners
                    owners[owner] = jobs
                if not job.future.done():
                    return job
        return None

    def _dispatch(self) -> None:
        while self._running < self.threads:
            job = self._next_job()
            if job is None:
                return
            self._running += 1
            cf = self._executor.submit(job.fn, *job.args)
            fut = asyncio.wrap_future(cf)
            fut.add_done_callback(lambda f, job=job: self._done(job, f))

    def _done(self, job: _Job, f: asyncio.Future) -> None:
        self._running -= 1
        self.completed += 1
        if not job.future.done():
            if f.cancelled():
                job.future.cancel()
            elif f.exception() is not None:
                job.future.set_exception(f.exception())
            else:
                job.future.set_result(f.result())
        self._dispatch()

    def cancel_owner(self, owner) -> int:
        """Drop every queued job of ``owner`` (its running job finishes; its result is dropped)."""
        dropped = 0
        for owners in self._queues.values():
            for job in owners.pop(owner, ()):
                if not job.future.done():
                    job.future.set_exception(PoolClosed("the session ended"))
                    job.future.exception()  # retrieved: no "never retrieved" warning
                dropped += 1
        return dropped

    @property
    def queued(self) -> int:
        return sum(len(jobs) for owners in self._queues.values() for jobs in owners.values())

    @property
    def running(self) -> int:
        return self._running

    # -- searches ------------------------------------------------------------------------------------
    def try_start_search(self, token) -> bool:
        """Claim a search slot for ``token``; False when the worker already runs ``max_searches``."""
        with self._search_lock:
            if len(self.searches) >= self.max_searches:
                return False
            self.searches.add(token)
            return True

    def end_search(self, token) -> None:
        """Give the slot back (from any thread: a search ends in its worker thread, also after its
        session closed, when no document callback would run any more)."""
        with self._search_lock:
            self.searches.discard(token)


_POOL: WorkerPool | None = None


def pool() -> WorkerPool:
    """The worker process's pool (created on first use, so after --num-procs forks)."""
    global _POOL
    if _POOL is None:
        _POOL = WorkerPool()
    return _POOL


# --------------------------------------------------------------------------------------------------
# One session
# --------------------------------------------------------------------------------------------------

@dataclass
class ViewSlot:
    view: Any
    drawn_inputs: Any = None
    drawn_revision: int = -1
    ever_drawn: bool = False
    seconds: float = 0.0
    #: drawn from its drag_inputs (a coarser grid): to be refined when the drag ends
    coarse: bool = False
    #: the newest revision drawn (or confirmed current) at full resolution
    full_revision: int = -1

    def advance(self, revision: int) -> None:
        self.drawn_revision = revision
        if not self.coarse:
            self.full_revision = revision


_MISSING = object()


def _compute_all(jobs):
    """Pool thread: compute each view's result; an exception is the result (drawn as a message)."""
    out = []
    for compute, inputs in jobs:
        t0 = time.perf_counter()
        try:
            out.append((compute(inputs), time.perf_counter() - t0))
        except Exception as exc:  # noqa: BLE001 - reported by the draw step
            log.exception("view computation failed")
            out.append((exc, time.perf_counter() - t0))
    return out


class SessionScheduler:
    """Keeps one session's due views current (see the module docstring)."""

    def __init__(self, state: SessionState, *, doc=None, worker_pool: WorkerPool | None = None,
                 on_status: Callable[[], None] | None = None, on_error: Callable[[Any, BaseException], None] | None = None,
                 hold: Callable | None = None):
        self.state = state
        #: the document hold of one stage's draws (panel.io.hold; injectable for tests)
        self._hold = hold
        self.doc = doc
        self.pool = worker_pool
        self.slots: dict[str, ViewSlot] = {}
        self.active_tab: str | None = None
        self.revision = 0
        self.snapshot: Snapshot = state.snapshot(0)
        self.on_status = on_status or (lambda: None)
        self.on_error = on_error or (lambda view, exc: None)
        self.seq_sent = 0
        #: the newest message whose paint the page was asked to report (0: none)
        self.seq_asked = 0
        self.seq_painted = 0
        #: inputs of each view for the current snapshot (a snapshot never changes: computed once)
        self._inputs_memo: dict[str, Any] = {}
        self._memo_revision = 0
        self.messages = 0
        self._painted = asyncio.Event() if doc is not None else None
        self._changed = asyncio.Event() if doc is not None else None
        self._running = False
        self._closed = False
        self._ticks: set[asyncio.Future] = set()
        #: a slider is being dragged: views with drag_inputs compute on their coarser grid
        self.dragging = False
        self._last_drag_step = 0.0
        self._drag_timer = None
        #: With a server the runner starts once the page is up (start(): Panel's onload), so the
        #: first page carries only what draw_now() drew into it.
        self.started = doc is None
        state.on_change(self.invalidate)

    # -- views ---------------------------------------------------------------------------------------
    def add_view(self, view) -> None:
        self.slots[view.name] = ViewSlot(view)

    def due(self, slot: ViewSlot) -> bool:
        tab = type(slot.view).tab
        return tab is None or tab == self.active_tab

    def _coarse(self, slot: ViewSlot) -> bool:
        """Is ``slot`` computed on its drag grid now (a drag is in progress and it has one)?"""
        return self.dragging and getattr(type(slot.view), "drag_inputs", None) is not None

    def _inputs(self, slot: ViewSlot, snap: Snapshot):
        full = self._full_inputs(slot, snap)
        return type(slot.view).drag_inputs(full) if self._coarse(slot) else full

    def _full_inputs(self, slot: ViewSlot, snap: Snapshot):
        cls = type(slot.view)
        if snap is not self.snapshot:
            return cls.inputs(Reads(snap, cls.reads))
        if self._memo_revision != snap.revision:
            self._inputs_memo = {}
            self._memo_revision = snap.revision
        name = slot.view.name
        try:
            return self._inputs_memo[name]
        except KeyError:
            value = self._inputs_memo[name] = cls.inputs(Reads(snap, cls.reads))
            return value

    def _current(self, slot: ViewSlot, snap: Snapshot) -> bool:
        """Does ``slot`` show ``snap`` (at the resolution due now, or at full resolution)?"""
        drawn = slot.drawn_inputs
        return drawn == self._inputs(slot, snap) or (self._coarse(slot) and drawn == self._full_inputs(slot, snap))

    def stale(self, slot: ViewSlot, snap: Snapshot | None = None) -> bool:
        snap = snap or self.snapshot
        return not slot.ever_drawn or not self._current(slot, snap)

    @property
    def complete(self) -> int:
        """The newest revision that every due view has drawn (or drawn a later one of) at full
        resolution (a drag's coarse draws do not count)."""
        revs = [s.full_revision if s.coarse else s.drawn_revision for s in self.slots.values() if self.due(s)]
        return min(revs) if revs else self.revision

    @property
    def busy(self) -> bool:
        return self.complete < self.revision

    # -- changes ---------------------------------------------------------------------------------------
    def invalidate(self, names: set[str]) -> None:
        """An accepted change of ``names``: new revision; current views advance, stale ones wait."""
        if self._closed:
            return
        self.started = True  # a change came from the live page: it is up (whatever Panel's onload does)
        self.revision += 1
        self.snapshot = snap = self.state.snapshot(self.revision)
        for slot in self.slots.values():
            if not self.due(slot) or not slot.ever_drawn:
                continue
            cls = type(slot.view)
            if not reads_match(cls.reads, names) or self._current(slot, snap):
                slot.advance(self.revision)  # nothing of it changed: it is current
        if self._changed is not None:
            self._changed.set()
        self.kick()

    def _advance_current(self) -> None:
        """Every due view whose drawn inputs equal its inputs now is current."""
        for slot in self.slots.values():
            if self.due(slot) and slot.ever_drawn and not self.stale(slot):
                slot.advance(self.revision)

    def set_active_tab(self, tab: str | None) -> None:
        self.active_tab = tab
        self._advance_current()  # views of the tab just opened that are current advance
        self.kick()

    # -- drags ---------------------------------------------------------------------------------------
    def drag_step(self) -> None:
        """A slider moved without being released (its ``value`` without ``value_throttled``): until
        :meth:`drag_end` (or :data:`DRAG_IDLE_S` without a step), views with ``drag_inputs``
        compute on their coarser grid. Call it before the step is submitted."""
        if self._closed:
            return
        self._last_drag_step = time.monotonic()
        self.dragging = True  # what is drawn stays current: only a new design is computed coarse
        self._arm_drag_timer(DRAG_IDLE_S)

    def drag_end(self) -> None:
        """The slider was released: views drawn coarse are refined (their full inputs differ)."""
        if self._drag_timer is not None:
            self._drag_timer.cancel()
            self._drag_timer = None
        if not self.dragging or self._closed:
            return
        self.dragging = False
        self._advance_current()
        self.kick()

    def _arm_drag_timer(self, delay: float) -> None:
        if self._drag_timer is not None or self.doc is None:
            return
        try:
            loop = asyncio.get_running_loop()
        except RuntimeError:  # no loop (a test without a server): drag_end() ends the drag
            return
        self._drag_timer = loop.call_later(delay, self._drag_idle)

    def _drag_idle(self) -> None:
        """Timer: end the drag if no step came for DRAG_IDLE_S, else look again when it would be."""
        self._drag_timer = None
        if not self.dragging or self._closed:
            return
        left = self._last_drag_step + DRAG_IDLE_S - time.monotonic()
        if left > 0.005:
            self._arm_drag_timer(left)
        else:
            self.call_soon(self.drag_end)  # in a locked tick, like a release

    def kick(self) -> None:
        """Make sure the runner will bring every due view up to date."""
        if self._closed:
            return
        if self.doc is None:
            self.run_now()
            return
        if not self.started:
            return
        if not self._running:
            self._running = True
            self.doc.add_next_tick_callback(self._run)

    def start(self) -> None:
        """The page is up (Panel's onload: the browser rendered the first document, and with it
        the first page's stage 0): bring the rest of the due views up to date."""
        self.started = True
        self.painted(self.seq_sent)  # the status Div reports changes only, never its first render
        self.kick()

    # -- running without a server (tests, notebooks): everything at once, in stage order ----------------
    def run_now(self, max_stage: int | None = None) -> None:
        """Compute and draw every stale due view now, on this thread (tests; the first page's stage 0)."""
        snap = self.snapshot
        for stage in sorted({type(s.view).stage for s in self.slots.values()}):
            if max_stage is not None and stage > max_stage:
                break
            slots = self._stale_slots(stage, snap)
            if not slots:
                continue
            inputs = [self._inputs(s, snap) for s in slots]
            results = [(i, 0.0) if type(s.view).compute is None else _compute_all([(type(s.view).compute, i)])[0]
                       for s, i in zip(slots, inputs)]
            self._draw(slots, inputs, results, snap)
        self.on_status()

    def _stale_slots(self, stage: int, snap: Snapshot) -> list[ViewSlot]:
        out = [s for s in self.slots.values()
               if type(s.view).stage == stage and self.due(s) and self.stale(s, snap)]
        return sorted(out, key=lambda s: (type(s.view).order, s.view.name))

    # -- running in the server --------------------------------------------------------------------------
    @without_document_lock
    async def _run(self) -> None:
        """The runner (see the module docstring); runs without the document lock (Bokeh's pattern
        for slow work), so the session's own messages are handled while it waits; every model
        change happens in a locked tick (:meth:`_on_loop`)."""
        try:
            cursor = 0
            while not self._closed:
                snap = self.snapshot
                stages = sorted({type(s.view).stage for s in self.slots.values()})
                if self._stale_slots(0, snap):
                    stage = 0
                else:
                    later = [st for st in stages if st >= max(cursor, 1) and self._stale_slots(st, snap)]
                    if not later:
                        if cursor > 1 and any(self._stale_slots(st, snap) for st in stages if 0 < st < cursor):
                            cursor = 0  # a new pass for what changed meanwhile
                            continue
                        break
                    stage = later[0]
                await self._run_stage(stage, snap)
                cursor = max(cursor, stage + 1)
        except Exception:  # noqa: BLE001 - never let the runner die silently
            log.exception("update runner failed")
        finally:
            self._running = False
            if not self._closed and self.doc is not None:
                self._on_loop_nowait(self.on_status)

    async def _run_stage(self, stage: int, snap: Snapshot) -> None:
        slots = self._stale_slots(stage, snap)
        inputs = [self._inputs(s, snap) for s in slots]
        pooled = [(type(s.view).compute, i) for s, i in zip(slots, inputs) if type(s.view).compute is not None]
        pooled_results = iter(())
        if pooled:
            job = self.pool.submit(self, stage, _compute_all, pooled)
            if stage > 0:  # a newer change gets its Bode view while this stage computes
                await self._while_waiting(job)
            try:
                pooled_results = iter(await job)
            except PoolClosed:
                return
        results = [(i, 0.0) if type(s.view).compute is None else next(pooled_results) for s, i in zip(slots, inputs)]
        if stage > 0:
            await self._wait_painted()
        if self._closed:
            return
        await self._on_loop(lambda: self._draw(slots, inputs, results, snap))

    async def _while_waiting(self, job: asyncio.Future) -> None:
        """Until ``job`` is done, draw stage 0 for every newer change as soon as it arrives."""
        while not job.done() and not self._closed:
            self._changed.clear()
            waiter = asyncio.ensure_future(self._changed.wait())
            try:
                await asyncio.wait([job, waiter], return_when=asyncio.FIRST_COMPLETED)
            finally:
                waiter.cancel()
            if not job.done() and self._stale_slots(0, self.snapshot):
                await self._run_stage(0, self.snapshot)

    async def _wait_painted(self) -> None:
        if self.seq_painted >= self.seq_asked or self._painted is None or PAINT_WAIT_S <= 0:
            return
        self._painted.clear()
        deadline = time.monotonic() + PAINT_WAIT_S
        while self.seq_painted < self.seq_asked and not self._closed:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return
            try:
                await asyncio.wait_for(self._painted.wait(), remaining)
            except asyncio.TimeoutError:
                return
            self._painted.clear()

    def painted(self, seq: int) -> None:
        """The page reports that it painted message ``seq`` (the status element's acknowledgement)."""
        if isinstance(seq, int) and not isinstance(seq, bool) and seq > self.seq_painted:
            self.seq_painted = min(seq, self.seq_sent)
            if self._painted is not None:
                self._painted.set()

    def _later_stage_due(self, stage: int) -> bool:
        """Will a stage after ``stage`` be sent for the newest snapshot (and wait for this paint)?"""
        snap = self.snapshot
        return any(type(s.view).stage > stage and self.due(s) and self.stale(s, snap) for s in self.slots.values())

    def _draw(self, slots, inputs, results, snap: Snapshot) -> None:
        """Draw one stage (in a locked tick when served) and advance the status: one message."""
        newest = self.snapshot
        stage = type(slots[0].view).stage if slots else 0
        with self.held():
            for slot, inp, (result, seconds) in zip(slots, inputs, results):
                slot.seconds = seconds
                try:
                    if isinstance(result, BaseException):
                        raise result
                    slot.view.draw(result)
                except Exception as exc:  # noqa: BLE001 - a message, never a traceback
                    log.exception("drawing %s failed", slot.view.name)
                    self.on_error(slot.view, exc)
                slot.drawn_inputs = inp
                slot.ever_drawn = True
                slot.coarse = (getattr(type(slot.view), "drag_inputs", None) is not None
                               and inp != self._full_inputs(slot, snap))
                current = newest is snap or (self.due(slot) and self._current(slot, newest))
                slot.advance(newest.revision if current else snap.revision)
            self.seq_sent += 1
            self.messages += 1
            if self.doc is not None and self._later_stage_due(stage):
                self.seq_asked = self.seq_sent  # the next stage waits until the page painted this one
            self.on_status()

    def held(self):
        """One document hold: the model changes inside go to the browser as one message."""
        if self._hold is not None:
            return self._hold(self.doc)
        if not isinstance(self.doc, Document):  # none, or a stand-in in tests
            return _nullcontext()
        from panel.io import hold

        return hold(self.doc)

    # -- the event loop --------------------------------------------------------------------------------
    async def _on_loop(self, fn) -> None:
        """Run ``fn`` in its own locked tick of the session's document and wait for it."""
        doc = self.doc
        if doc is None:
            if not self._closed:
                fn()
            return
        done = asyncio.get_running_loop().create_future()

        def tick():
            try:
                if not self._closed:
                    with self._as_current(doc):
                        fn()
            finally:
                if not done.done():
                    done.set_result(None)

        self._ticks.add(done)
        try:
            doc.add_next_tick_callback(tick)
            await done
        finally:
            self._ticks.discard(done)

    def call_soon(self, fn) -> None:
        """Run ``fn`` in a locked tick of the session's document (safe from any thread); dropped
        once the session has closed (Bokeh runs no callback of a destroyed document)."""
        doc = self.doc
        if doc is None:
            if not self._closed:
                fn()
            return

        def tick():
            if not self._closed:
                with self._as_current(doc):
                    fn()

        doc.add_next_tick_callback(tick)

    _on_loop_nowait = call_soon

    @staticmethod
    def _as_current(doc):
        """Panel applies a change to its models at once only while their document is Panel's
        current one (``panel.io.state.set_curdoc``); a bare next-tick callback is not."""
        if not isinstance(doc, Document):
            return _nullcontext()
        from panel.io.state import set_curdoc

        return set_curdoc(doc)

    # -- lifetime -------------------------------------------------------------------------------------
    def close(self) -> None:
        """The session ended: drop its queued work and end every wait (nothing keeps it alive)."""
        self._closed = True
        if self._drag_timer is not None:
            self._drag_timer.cancel()
            self._drag_timer = None
        if self.pool is not None:
            self.pool.cancel_owner(self)
        for done in list(self._ticks):
            if not done.done():
                done.set_result(None)
        if self._painted is not None:
            self._painted.set()
        for slot in self.slots.values():
            try:
                slot.view.close()
            except Exception:  # noqa: BLE001
                log.debug("closing %s failed", slot.view.name, exc_info=True)
        self.doc = None


def watch_drags(scheduler: SessionScheduler, bindings) -> list:
    """Tell ``scheduler`` about drags of the bound sliders: a ``value`` from the browser that is
    not its ``value_throttled`` is a step of a drag (:meth:`SessionScheduler.drag_step`), a
    ``value_throttled`` the release (:meth:`SessionScheduler.drag_end`). A key press sends both
    (the release at once), so it is never computed coarse; values the server mirrors into a
    widget (``binding.syncing``) are no drag. Returns the watchers for :func:`unwatch_drags`."""
    watchers = []
    for binding in bindings:
        widget = binding.widget
        if binding.prop != "value" or "value_throttled" not in widget.param:
            continue

        def on_value(event, binding=binding):
            if not binding.syncing and event.new != binding.widget.value_throttled:
                scheduler.drag_step()

        def on_release(event, binding=binding):
            if not binding.syncing:
                scheduler.drag_end()

        watchers.append((widget, widget.param.watch(on_value, "value")))
        watchers.append((widget, widget.param.watch(on_release, "value_throttled")))
    return watchers


def unwatch_drags(watchers: list) -> None:
    for widget, watcher in watchers:
        try:
            widget.param.unwatch(watcher)
        except Exception:  # noqa: BLE001
            pass
    watchers.clear()


class _nullcontext:
    def __enter__(self):
        return None

    def __exit__(self, *exc):
        return False
