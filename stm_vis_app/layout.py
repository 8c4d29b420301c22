"""The page's layout, in one place: header, sidebar, the key strip, the tabs.

No Panel template: a header, a sidebar that scrolls on its own, and a main area whose key strip
sticks to its top while the tabs scroll below it. Each tab's content is its registered
``layout`` (stm_vis_app/views/registry.py), built when the tab is first opened. The skeleton
shown before the page is live is ``app/templates/index.html``.

Every size of screen is the same page, laid out by CSS media queries (no server round trip):

* wide (> :data:`MEDIUM_MAX_PX`): sidebar of :data:`SIDEBAR_WIDTH` px beside the main area;
* medium (:data:`PHONE_MAX_PX` < width ≤ :data:`MEDIUM_MAX_PX`, e.g. a 1024 px laptop or tablet):
  a narrower sidebar (:data:`SIDEBAR_WIDTH_MEDIUM` px), side-by-side plots stacked;
* phone (≤ :data:`PHONE_MAX_PX`): the sidebar is a drawer opened by the header's "Controls"
  button (in the browser, no round trip), the main area and its plots take the whole width.

Panel puts each component in its own shadow root, whose ``:host`` rules size it; a rule written
by the *parent* (its ``stylesheets``) for the child's class wins over them (CSS cascade: for
normal declarations the outer tree beats ``:host``), which is how the rules below resize
children without ``!important``.
"""

from __future__ import annotations

import os

import panel as pn

from stm_vis_app import compat
from stm_vis_app.views.controls import heading

TITLE = "stm-vis · STM vibration isolation stack (Oliva et al., RSI 63, 3326, 1992)"
TITLE_SHORT = "stm-vis · isolation stack"
SIDEBAR_WIDTH = 380
SIDEBAR_WIDTH_MEDIUM = 320
HEADER_HEIGHT = 48
#: Widest screen laid out as a phone [CSS px] (phones in portrait are 360-430 px wide).
PHONE_MAX_PX = 760
#: Widest screen with the medium layout [CSS px] (1024 px laptops and tablets in landscape).
MEDIUM_MAX_PX = 1200

PAGE_CSS = f"""
:host {{ font-family: system-ui, -apple-system, 'Segoe UI', Roboto, 'Helvetica Neue', Arial, sans-serif; }}
.page-body, .page-header-row {{ min-width: 0; }}
@media (max-width: {PHONE_MAX_PX}px) {{
  :host {{ min-width: 0; width: 100%; }}
}}
"""

#: Rules of the row holding the sidebar and the main area (they size those two children).
BODY_CSS = f"""
:host {{ min-width: 0; }}
.main-area {{ min-width: 0; }}
@media (max-width: {MEDIUM_MAX_PX}px) {{
  .sidebar {{ width: {SIDEBAR_WIDTH_MEDIUM}px; min-width: {SIDEBAR_WIDTH_MEDIUM}px; flex: 0 0 {SIDEBAR_WIDTH_MEDIUM}px; }}
}}
@media (max-width: {PHONE_MAX_PX}px) {{
  .sidebar {{ position: fixed; top: {HEADER_HEIGHT}px; left: 0; z-index: 60; width: min({SIDEBAR_WIDTH}px, 92vw);
              min-width: 0; flex: none; transform: translateX(-105%); visibility: hidden;
              transition: transform 0.2s ease, visibility 0.2s; box-shadow: 0 0 24px rgba(0, 0, 0, 0.35); }}
  .sidebar.drawer-open {{ transform: none; visibility: visible; }}
  .main-area {{ width: 100%; flex: 1 1 100%; overflow-x: hidden; }}
}}
@media (prefers-reduced-motion: reduce) {{ .sidebar {{ transition: none; }} }}
"""

#: The sidebar (and the phone's drawer) scrolls its parts at their own height: Bokeh caps a
#: child's height at its parent's (``max-height: 100%``), and the controls' column, capped at the
#: sidebar's height below its content, let "Export and import" be drawn over its last sections.
SIDEBAR_CSS = """
:host > * { max-height: none; flex-shrink: 0; }
"""

#: The main area: on a phone the key strip scrolls away with the page (sticky, it would cover a
#: third of the screen).
MAIN_CSS = f"""
@media (max-width: {PHONE_MAX_PX}px) {{ .key-strip {{ position: static !important; }} }}
"""
#: The header row: the drawer button exists only on phones.
HEADER_CSS = f"""
:host {{ background: #1f3b73; min-width: 0; }}
.btn-drawer {{ display: none; }}
@media (max-width: {PHONE_MAX_PX}px) {{ .btn-drawer {{ display: block; }} .page-header {{ min-width: 0; }} }}
"""
TITLE_CSS = f"""
.t-short {{ display: none; }}
@media (max-width: {PHONE_MAX_PX}px) {{
  .t-long {{ display: none; }} .t-short {{ display: inline; }} .title {{ font-size: 16px !important; padding: 0 8px !important; }}
}}
"""
HEADER_HTML = (f"<div class='title' style='height:{HEADER_HEIGHT}px;display:flex;align-items:center;gap:24px;padding:0 16px;"
               "background:#1f3b73;color:#fff;font:600 18px system-ui,-apple-system,Segoe UI,Roboto,Arial,sans-serif;"
               "white-space:nowrap;overflow:hidden;text-overflow:ellipsis;'>"
               f"<span class='t-long'>{TITLE}</span><span class='t-short' title='{TITLE}'>{TITLE_SHORT}</span>{{banner}}</div>")
#: Shown in the header when deploy/serve.sh was told this server has no login (STM_VIS_AUTH=none).
NO_LOGIN = "No login: anyone who can reach this server can use this page"


def header_html() -> str:
    """The header; it says so when the server has no login (``STM_VIS_AUTH=none``, read per session)."""
    banner = (f"<span class='app-no-login' style='font-weight:400;font-size:14px;color:#fff;white-space:normal'>{NO_LOGIN}</span>"
              if os.environ.get("STM_VIS_AUTH") == "none" else "")
    return HEADER_HTML.format(banner=banner)


class DrawerButton(pn.custom.JSComponent):
    """The header's "Controls" button on phones: opens and closes the sidebar drawer in the
    browser (a class on the sidebar's element; no server round trip). A component of its own
    rather than ``Button.js_on_click(args=...)``, whose link registry would keep the sidebar, and
    with it the closed session, alive (panel/links.py keys a WeakKeyDictionary by the button
    and stores the button in the value)."""

    _esm = """
    export function render({ el }) {
      const b = document.createElement('button');
      b.type = 'button';
      b.className = 'drawer-toggle';
      b.setAttribute('aria-expanded', 'false');
      b.textContent = '☰ Controls';
      const find = (root) => {
        const hit = root.querySelector('.sidebar');
        if (hit) return hit;
        for (const e of root.querySelectorAll('*')) { if (e.shadowRoot) { const r = find(e.shadowRoot); if (r) return r; } }
        return null;
      };
      const set = (open) => {
        const sb = find(document);
        if (!sb) return;
        sb.classList.toggle('drawer-open', open);
        b.textContent = open ? '✕ Close' : '☰ Controls';
        b.setAttribute('aria-expanded', String(open));
        b.setAttribute('aria-label', open ? 'Close the design controls' : 'Open the design controls');
      };
      b.setAttribute('aria-label', 'Open the design controls');
      b.addEventListener('click', () => set(b.getAttribute('aria-expanded') !== 'true'));
      document.addEventListener('keydown', (e) => { if (e.key === 'Escape') set(false); });
      el.appendChild(b);
    }
    """
    _stylesheets = ["""
    .drawer-toggle { height: 34px; padding: 0 12px; border: 1px solid #ffffff88; border-radius: 6px; background: #ffffff;
                     color: #1f3b73; font: 600 14px system-ui, -apple-system, 'Segoe UI', Roboto, Arial, sans-serif;
                     cursor: pointer; white-space: nowrap; }
    .drawer-toggle:focus-visible { outline: 3px solid #ffd33d; outline-offset: 1px; }
    """]


#: Side-by-side cards of a tab: stacked below MEDIUM_MAX_PX (a 1024 px screen has no room for two plots).
STACK_CSS = f"""
@media (max-width: {MEDIUM_MAX_PX}px) {{
  :host {{ flex-direction: column !important; flex-wrap: nowrap !important; }}
}}
"""
STACKED_CHILD_CSS = f"""
@media (max-width: {MEDIUM_MAX_PX}px) {{
  :host {{ width: calc(100% - 12px) !important; max-width: calc(100% - 12px) !important; align-self: stretch !important;
           flex: 0 0 auto !important; }}
}}
"""
#: Tab headers wrap onto a second line rather than being cut (every header visible at any width).
#: The Tabs also get :data:`stm_vis_app.compat.TABS_FIT_CSS`: each tab as tall as its own content.
TABS_CSS = f"""
.bk-header, .bk-headers-wrapper {{ flex-wrap: wrap; overflow: visible; }}
.bk-header .bk-tab {{ white-space: nowrap; }}
@media (max-width: {PHONE_MAX_PX}px) {{ .bk-header .bk-tab {{ padding: 3px 6px; font-size: 12px; }} }}
"""
#: The status line on a phone: one line across the bottom.
STATUS_PHONE_CSS = f"""
@media (max-width: {MEDIUM_MAX_PX}px) {{ :host {{ width: {SIDEBAR_WIDTH_MEDIUM - 16}px !important; }} }}
@media (max-width: {PHONE_MAX_PX}px) {{
  :host {{ width: 100vw !important; min-width: 0 !important; padding: 2px 8px !important; }}
}}
"""


#: A tab's own row (its inputs beside its results, laid out by the tab's module): on a phone the
#: parts go one below the other, each at the screen's width (side by side, the inputs' fixed
#: 320-340 px left a 50 px strip for the results and pushed the page past the screen's edge).
PHONE_STACK_CSS = f"""
@media (max-width: {PHONE_MAX_PX}px) {{
  :host {{ flex-direction: column !important; flex-wrap: nowrap !important; min-width: 0 !important; }}
}}
"""
#: Panel gives a stretching layout the sum of its fixed-width children as ``min-width`` (the
#: tabs and each tab's holder get the side-by-side width, 520 px on the instrument tab): on a
#: phone, where those children are stacked, that minimum would push the page past the screen.
PHONE_NO_MIN_WIDTH_CSS = f"""
@media (max-width: {PHONE_MAX_PX}px) {{ :host {{ min-width: 0 !important; }} }}
"""
PHONE_STACKED_CHILD_CSS = f"""
@media (max-width: {PHONE_MAX_PX}px) {{
  :host {{ width: auto !important; min-width: 0 !important; max-width: 100% !important; align-self: stretch !important;
           flex: 0 0 auto !important; }}
}}
"""


def phone_stacked(root):
    """``root`` (a tab's content) with its parts stacked on a phone when it is a row of them."""
    if isinstance(root, pn.Row):
        root.stylesheets = [*root.stylesheets, PHONE_STACK_CSS]
        for obj in root.objects:
            obj.stylesheets = [*obj.stylesheets, PHONE_STACKED_CHILD_CSS]
    return root


def responsive_row(*objects, **kw) -> pn.Row:
    """A row of cards that stacks them (each at full width) on screens up to MEDIUM_MAX_PX."""
    for obj in objects:
        obj.stylesheets = [*obj.stylesheets, STACKED_CHILD_CSS]
    return pn.Row(*objects, sizing_mode="stretch_width", stylesheets=[STACK_CSS], **kw)


def extra_roots(page) -> list:
    """The status line (fixed at the bottom of the sidebar) and the page address: roots of their
    own, so the status element is one shadow root deep (easy for tools and tests to find)."""
    page.status.element.styles = {"position": "fixed", "left": "0", "bottom": "0", "z-index": "40",
                                  "background": "#f6f8fa", "border-top": "1px solid #d0d7de",
                                  "font-size": "11px", "color": "#57606a", "padding": "8px"}
    page.status.element.update(width=SIDEBAR_WIDTH - 16, sizing_mode="fixed", margin=0,
                               stylesheets=[*page.status.element.stylesheets, STATUS_PHONE_CSS])  # a Bokeh Div
    return [page.status.element, page.views["url"].panel()]


def build(page) -> pn.viewable.Viewable:
    """The page of one session (``page``: stm_vis_app.page.Page)."""
    v = page.views
    title = pn.pane.HTML(header_html(), sizing_mode="stretch_width", margin=0, css_classes=["page-header"],
                         stylesheets=[TITLE_CSS])
    sidebar = pn.Column(
        v["controls"].panel(),
        heading("Export and import"),
        page.export.panel(),
        pn.Spacer(height=36),  # room for the status line fixed below the sidebar (status_root)
        width=SIDEBAR_WIDTH, css_classes=["sidebar"], margin=0, stylesheets=[SIDEBAR_CSS],
        styles={"overflow-y": "auto", "height": f"calc(100dvh - {HEADER_HEIGHT}px)", "border-right": "1px solid #d0d7de",
                "background": "#f6f8fa"},
    )
    drawer = DrawerButton(css_classes=["btn-drawer"], width=112, height=34, margin=(7, 0, 7, 8))
    header = pn.Row(drawer, title, sizing_mode="stretch_width", margin=0, css_classes=["page-header-row"],
                    stylesheets=[HEADER_CSS])
    keys = v["keys"]
    key_strip = pn.Column(
        keys.numbers, keys.extend, keys.paper, page.messages.error, page.messages.note, page.messages.info,
        sizing_mode="stretch_width", css_classes=["key-strip"], margin=0,
        styles={"position": "sticky", "top": "0", "z-index": "20", "background": "#ffffff",
                "border-bottom": "1px solid #d0d7de"},
    )
    for tab in page.tab_specs:
        holder = page.tab_holder(tab.id)
        holder.stylesheets = [*holder.stylesheets, PHONE_NO_MIN_WIDTH_CSS]
    page.tabs = pn.Tabs(*[(tab.title, page.tab_holder(tab.id)) for tab in page.tab_specs],
                        sizing_mode="stretch_width", css_classes=["main-tabs"], margin=(4, 4),
                        stylesheets=[TABS_CSS, PHONE_NO_MIN_WIDTH_CSS, compat.TABS_FIT_CSS])
    main = pn.Column(key_strip, page.tabs, pn.Spacer(height=24), sizing_mode="stretch_width", css_classes=["main-area"],
                     margin=0, stylesheets=[MAIN_CSS], styles={"overflow-y": "auto", "height": f"calc(100dvh - {HEADER_HEIGHT}px)"})
    body = pn.Row(sidebar, main, sizing_mode="stretch_width", margin=0, css_classes=["page-body"], stylesheets=[BODY_CSS])
    return pn.Column(header, body, sizing_mode="stretch_width", margin=0, stylesheets=[PAGE_CSS])
