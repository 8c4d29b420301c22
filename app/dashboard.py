"""The page: one DesignState, the views drawing it, and the order in which they update.

Update order after an accepted change (``state.revision`` advances):

1. at once, in one message (``hold``): widgets mirror the state, Bode view, key numbers
   (and nothing more when the change leaves the surface and trend as drawn: K, the target,
   the stages shown, the compare mode);
2. in one message, SURFACE_GAP_MS after step 1's at the earliest: 3D surface and map;
3. PEAKS_GAP_MS after step 2's at the earliest: the main-peak ridge on the map and the peak
   trend (one peak search per K).

Steps 2 and 3 compute off the event loop: their vis_core sweeps run in a shared thread
pool (warming app.results' caches), and only the cheap model updates run on the loop.
Bokeh serves every session of a process from one loop, so this keeps one user's heavy
design from freezing everybody else's sliders (issue #5 §3; tests/deploy/test_event_loop.py).
If the design changes while a sweep runs, the newest design is computed before anything is
drawn, so work never queues behind a drag.

Each step is computed at once and sent after the previous step's message has gone out and
the browser has had time to draw it, so the Bode redraw never waits for the surface, nor the
surface for the peak trend. A loading indicator is put on
the later panes only when their last computation was slow (> SLOW_S), so a fast update
does not flash it.
"""

from __future__ import annotations

import asyncio
import logging
import time
from concurrent.futures import ThreadPoolExecutor

import panel as pn
from bokeh.document import without_document_lock
from panel.io import hold
from panel.io.state import set_curdoc

from app.safety import report
from app.state import DesignState
from app.theme import SYSTEM_FONT
from app.views.bode import BodeView
from app.views.controls import ControlsView
from app.views.export import ExportView
from app.views.keynumbers import KeyNumbersView
from app.views.messages import MessagesView
from app.views.peaks import PeaksView
from app.views.status import StatusView
from app.views.surface import SurfaceView, ridge_data, surface_data
from app.views.peaks import trend_for
from app.views.floor_to_tip import add_tabs  # issue 4: floor-to-tip tabs

log = logging.getLogger("stm_vis.app")

#: Shared by every session of the process: the sweeps are numpy code, and two workers
#: match this machine's cores without letting one user's backlog grow unbounded.
SWEEPS = ThreadPoolExecutor(max_workers=2, thread_name_prefix="stm-vis-sweep")

#: A step-2 computation slower than this shows the loading indicator next time [s].
SLOW_S = 0.3
#: The browser draws one message at a time, so each later message leaves only once the
#: browser should have drawn the one before; until then the server computes the next step.
#: Sent sooner, a message only queues in the browser and holds back the frame that shows the
#: earlier one. Sized from Chromium traces on this machine (software WebGL, tests/browser):
#: * Bode message -> surface message [ms]: BokehJS applies the Bode data and paints it within
#:   ~10 + 45..60 ms of its arrival; plotly's redraw (~85 ms of JS) must not start before.
SURFACE_GAP_MS = 75
#: * surface message -> ridge and peak-trend message [ms]: plotly's react (~85 ms) and one
#:   WebGL frame of the 150 x 300 surface (~170 ms: a pick pass and a draw pass). On a real
#:   GPU this only delays the trend by at most this much; here, sent at once, its 50 ms of
#:   BokehJS work landed between the surface's frame and the next one.
PEAKS_GAP_MS = 250

#: Keep the key numbers in sight: the first block of the scrolling main area sticks to its top.
STICKY_CSS = """
#main > .card-margin:first-child { position: sticky; top: 0; z-index: 30; background: var(--background-color, #ffffff); }
"""

TITLE = "stm-vis · STM vibration isolation stack (Oliva et al., RSI 63, 3326, 1992)"


def _session_doc():
    doc = pn.state.curdoc
    return doc if doc is not None and doc.session_context is not None else None


class Dashboard:
    """Owns the state and the views of one browser session."""

    def __init__(self, state: DesignState | None = None):
        self.state = state or DesignState()
        s = self.state
        self.messages = MessagesView(s)
        self.status = StatusView(s)
        self.keys = KeyNumbersView(s)
        self.bode = BodeView(s)
        self.surface = SurfaceView(s, on_pick_k=self._pick_k)
        self.peaks = PeaksView(s)
        self.controls = ControlsView(s)
        self.export = ExportView(s)
        self._doc = _session_doc()
        self._slow_pending = False
        self._sent_at = {"fast": 0.0, "surface": 0.0}  # time.monotonic() when each message left
        self._ticks: set[asyncio.Future] = set()  # draws waiting for their tick (_on_loop)
        self._seconds = {"surface": 0.0, "peaks": 0.0}
        self._watchers = [
            s.param.watch(self._on_revision, "revision"),
            s.param.watch(self._on_error, ["error", "error_count"]),
        ]
        self._refresh_fast()
        if self._doc is None:
            self._refresh_surface()
            self._refresh_peaks()
        else:
            # First paint with the Bode view and key numbers only; the surface, map and peak
            # trend follow once the page is up (data-busy stays "true" until they have).
            pn.state.onload(self._after_first_paint)

    # -- updates ------------------------------------------------------------------------
    def _pick_k(self, k: float) -> None:
        try:
            self.state.submit(k_selected=min(max(k, 1.0), 1e6))
        except Exception as exc:  # noqa: BLE001
            report(self.state, exc, "picking K on the map")

    def _on_error(self, *events) -> None:
        self.messages.show_error(self.state.error)
        self.status.render()

    def _on_revision(self, event=None) -> None:
        self._refresh_fast()
        if self._doc is None:
            self._refresh_surface()  # tests and notebooks: no server loop, update at once
            self._refresh_peaks()
        elif not self._slow_pending and self.status.busy:  # not busy: steps 2-3 had nothing to draw
            self._slow_pending = True
            self._mark_loading()
            self._doc.add_next_tick_callback(self._slow_update)

    def _after_first_paint(self) -> None:
        if self._doc is not None and not self._slow_pending:
            self._slow_pending = True
            self._doc.add_next_tick_callback(self._slow_update)

    def _prefetch_surface(self) -> None:
        """Worker thread: compute (and cache) what the surface and map will draw."""
        surface_data(self.state, with_ridge=False)

    def _prefetch_peaks(self) -> None:
        """Worker thread: compute (and cache) the ridge and the peak trend."""
        ridge_data(self.state)
        trend_for(self.state)

    async def _on_loop(self, draw) -> None:
        """Run ``draw`` in its own locked tick of this session's document and wait for it."""
        done = asyncio.get_running_loop().create_future()

        def tick():
            try:
                draw()
            finally:
                if not done.done():
                    done.set_result(None)

        doc = self._doc
        if doc is None:
            return
        # A session closed before the tick ran never runs it; cleanup() then ends the wait,
        # or this coroutine (and through it the whole session) would be kept forever.
        self._ticks.add(done)
        try:
            doc.add_next_tick_callback(tick)
            await done
        finally:
            self._ticks.discard(done)

    @without_document_lock
    async def _slow_update(self) -> None:
        """Steps 2 and 3: sweeps in the pool, drawing on the loop, always for the newest design.

        Runs without the document lock (Bokeh's pattern for slow work), so this session's
        own slider messages are handled while its sweep runs; every model change happens in
        a locked tick (:meth:`_on_loop`).
        """
        loop = asyncio.get_running_loop()
        steps = (  # (compute in the pool, draw on the loop, message it follows, gap [ms])
            (self._prefetch_surface, self._surface_tick, "fast", SURFACE_GAP_MS),
            (self._prefetch_peaks, self._peaks_tick, "surface", PEAKS_GAP_MS),
        )
        try:
            while self._doc is not None:
                revision = self.state.revision
                for prefetch, draw, after, gap_ms in steps:
                    try:
                        await loop.run_in_executor(SWEEPS, prefetch)
                    except Exception:  # noqa: BLE001 - the draw step reports it to the user
                        log.debug("prefetch failed; the draw step reports it", exc_info=True)
                    wait = self._sent_at[after] + gap_ms / 1000.0 - time.monotonic()
                    if wait > 0 and self.state.revision == revision:
                        await asyncio.sleep(wait)
                    if self.state.revision != revision:
                        break  # a newer design arrived: compute that one first
                    await self._on_loop(draw)
                if self.state.revision == revision:
                    return
        finally:
            self._slow_pending = False

    def _mark_loading(self) -> None:
        if self._seconds["surface"] > SLOW_S:
            self.surface.plotly.loading = self.surface.map_pane.loading = True
        if self._seconds["peaks"] > SLOW_S:
            self.peaks.plot_pane.loading = True

    def _surface_tick(self) -> None:
        doc = self._doc
        if doc is None:  # session closed meanwhile
            return
        with set_curdoc(doc):  # Panel applies model changes at once only for the current doc
            self._refresh_surface()

    def _peaks_tick(self) -> None:
        doc = self._doc
        if doc is None:
            return
        with set_curdoc(doc):
            self._refresh_peaks()

    def _refresh_fast(self) -> None:
        try:
            # Widgets are mirrored outside hold(): in a held (combined) message the pushed
            # value_throttled (see controls.push_throttled) did not reach the browser, and the
            # user's next entry of the pre-preset value was lost (checked in Chromium).
            self.controls.sync()
        except Exception as exc:  # noqa: BLE001
            log.exception("widget sync failed")
            report(self.state, exc, "updating the controls")
        with hold(self._doc):
            try:
                self.bode.update(self.state)
                self.status.mark("bode", render=False)
                self.keys.update(self.state)
                self.status.mark("keys", render=False)
                k = self.keys.drawn["raw"]
                note = ""
                if k.main_peak_hz != k.main_peak_hz:  # nan
                    note = "This design has no resonance peak above 0 dB (heavily damped)."
                self.messages.show_info(note)
                if not self._slow_pending and self.surface.is_current(self.state) and self.peaks.is_current(self.state):
                    # K, the target, the stages shown, the compare mode: the surface, ridge and
                    # trend stay as drawn, so steps 2 and 3 are done in this same message.
                    self.surface.update_pick(self.state)
                    self.status.mark("surface", "peaks", render=False)
            except Exception as exc:  # noqa: BLE001
                log.exception("fast update failed")
                report(self.state, exc, "drawing the Bode view")
            finally:
                self.status.render()  # once, with what was drawn
        self._sent_at["fast"] = time.monotonic()  # hold() has sent the message

    def _refresh_surface(self) -> None:
        t0 = time.perf_counter()
        with hold(self._doc):
            try:
                self.surface.update(self.state)
                self.status.mark("surface")
            except Exception as exc:  # noqa: BLE001
                log.exception("surface update failed")
                report(self.state, exc, "drawing the surface")
            finally:
                self.surface.plotly.loading = self.surface.map_pane.loading = False
        self._sent_at["surface"] = time.monotonic()
        self._seconds["surface"] = time.perf_counter() - t0

    def _refresh_peaks(self) -> None:
        t0 = time.perf_counter()
        with hold(self._doc):
            try:
                self.surface.update_ridge(self.state)
                self.peaks.update(self.state)
                self.status.mark("peaks")
            except Exception as exc:  # noqa: BLE001
                log.exception("peak-trend update failed")
                report(self.state, exc, "drawing the peak trend")
            finally:
                self.peaks.plot_pane.loading = False
        self._seconds["peaks"] = time.perf_counter() - t0

    # -- lifetime -----------------------------------------------------------------------
    def cleanup(self, *_) -> None:
        """Drop watchers and callbacks so nothing keeps this session alive (panel #8580)."""
        for w in self._watchers:
            try:
                self.state.param.unwatch(w)
            except Exception:  # noqa: BLE001
                pass
        self._watchers = []
        self.surface._on_pick_k = None
        self.surface.map._event_callbacks = {}
        self._doc = None
        for done in list(self._ticks):  # their ticks will never run: let _slow_update end
            if not done.done():
                done.set_result(None)

    # -- layout -------------------------------------------------------------------------
    def main(self) -> list:
        bode = pn.Column(
            pn.pane.Bokeh(self.bode.mag, sizing_mode="stretch_width"),
            pn.pane.Bokeh(self.bode.phase, sizing_mode="stretch_width"),
            css_classes=["plot-bode"], sizing_mode="stretch_width",
        )
        sticky = pn.Column(
            self.keys.numbers, self.keys.paper, self.messages.error, self.messages.info,
            sizing_mode="stretch_width", css_classes=["key-strip"],
            styles={"position": "sticky", "top": "0", "z-index": "20", "background": "var(--background-color, #fff)",
                    "border-bottom": "1px solid #d0d7de"},
        )
        card = dict(sizing_mode="stretch_width", collapsible=False, margin=(6, 6), header_background="#eef2f8")
        return [
            sticky,
            pn.Card(bode, title="Bode view: magnitude and phase (Figs. 2, 3, 6); hover for f, dB, phase", **card),
            pn.Row(
                pn.Card(self.surface.plotly, title="Surface (Fig. 4): top stage over K and f; drag to rotate", **card),
                pn.Card(self.surface.map_pane, title="Map: the same data; tap a K to see its curve above", **card),
                sizing_mode="stretch_width",
            ),
            pn.Row(
                pn.Card(self.peaks.plot_pane, title="Peak trend (Fig. 5)", **card),
                pn.Card(self.peaks.current_pane, title="Power-law fits f = a·K^b for the current design", **card),
                sizing_mode="stretch_width",
            ),
            pn.Card(self.peaks.paper_pane,
                    title="Eq. 8: the paper's fits vs ours, for the paper's Fig. 5 design (n = 6, M = 0.03 kg)", **card),
        ]

    def sidebar(self) -> list:
        return [
            self.controls.panel(),
            pn.pane.HTML("<div style='font-weight:600;color:#1f3b73;margin-top:6px'>Export and import</div>", margin=(4, 8, 0, 8)),
            self.export.panel(),
            self.status.pane,
        ]

    def template(self):
        tmpl = pn.template.FastListTemplate(
            title=TITLE,
            sidebar=self.sidebar(),
            main=add_tabs(self, self.main()),
            sidebar_width=380,
            accent="#1f3b73",
            theme_toggle=False,
            font=SYSTEM_FONT,
            font_url="",  # offline: no Google Fonts (the FAST default)
            # Panel's spinner turns on for every callback, however short: two more messages per
            # change, and the issue asks for an indicator only when a computation is slow (the
            # panes' own loading state, _mark_loading).
            busy_indicator=None,
            main_layout=None,
            raw_css=[STICKY_CSS],
        )
        return tmpl
