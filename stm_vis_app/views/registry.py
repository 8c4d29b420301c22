"""The one place where views and tabs are registered.

A **view** is a class with ``@register_view`` that declares

* ``name``  — its key in the status element (``data-<name>``) and in the scheduler;
* ``tab``   — the tab it lives on (``None``: always visible, e.g. the key strip, the sidebar);
* ``stage`` — its message: 0 with the Bode view (the first result of a change; its markers and
  the key strip come with it, so the numbers always describe the curves shown), 1 with the
  other Bokeh views, 2 for the WebGL surface; lower stages are sent first;
* ``reads`` — the state it reads (``"design"``, ``"view.freq_range"``, ``"design.stack"`` …):
  :meth:`View.inputs` sees only that (:class:`stm_vis_app.session_state.Reads`), so the
  declaration cannot drift from the code;

and implements ``inputs(reads) -> hashable`` (cheap, on the event loop; equal inputs mean
nothing to redraw), ``compute(inputs) -> result`` (pure, in the worker pool; ``compute = None``
draws the inputs directly), ``draw(result)`` (data only, on the loop, under one document hold
with the other views of its stage) and ``panel()`` (its piece of the page).

A **tab** is ``register_tab(Tab(...))``: its id, title, order, the state parts it adds (their
fields go into links and the design JSON) and a ``layout(views)`` that arranges its views; a
``later(views)`` holds what the first paint can do without (stm_vis_app/page.py).

Adding a view is one class in a module under ``stm_vis_app/views/``; adding a tab with inputs
is one ``register_tab`` call and a ``Part`` class. Modules in this package are imported by
:func:`discover`, so no list elsewhere names them.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable, Hashable
from dataclasses import dataclass, field
from typing import Any, ClassVar

from stm_vis_app.parts import Part

_VIEWS: dict[str, type[View]] = {}
_TABS: dict[str, Tab] = {}
_DISCOVERED = False


class View:
    """Base class of every registered view (see the module docstring)."""

    name: ClassVar[str] = ""
    tab: ClassVar[str | None] = None
    stage: ClassVar[int] = 1
    reads: ClassVar[tuple[str, ...]] = ()
    #: Draw order within a stage (lower first).
    order: ClassVar[int] = 50
    #: None: the inputs are drawn directly (no pool job).
    compute: ClassVar[Callable[[Any], Any] | None] = None
    #: drag_inputs(inputs) -> cheaper inputs (a coarser grid) computed while a slider is dragged
    #: and refined when it is released (stm_vis_app/scheduler.py); None: always the full inputs.
    drag_inputs: ClassVar[Callable[[Any], Any] | None] = None

    def __init__(self, session):
        self.session = session
        self.state = session.state

    @staticmethod
    def inputs(s) -> Hashable:  # pragma: no cover - every view defines it
        raise NotImplementedError

    def draw(self, result) -> None:  # pragma: no cover
        raise NotImplementedError

    def panel(self):
        return None

    def close(self) -> None:
        """Drop references that could keep the session alive (callbacks to the session)."""


@dataclass(frozen=True)
class Tab:
    id: str
    title: str
    order: int
    parts: tuple[type[Part], ...] = ()
    #: layout(views: {name: View}, session) -> a Panel viewable for the tab's content
    layout: Callable[[dict, Any], Any] | None = None
    #: later(views, session) -> more objects appended to ``layout``'s column: on a served page
    #: they (and the tab's views of stage > 0) are built after the page's first paint, so the
    #: first page carries only the stage-0 views that ``layout`` shows; without a server, at once
    later: Callable[[dict, Any], list] | None = None
    css_class: str = ""
    extra: dict = field(default_factory=dict)


def register_view(cls: type[View]) -> type[View]:
    if not cls.name:
        raise ValueError(f"{cls.__name__} has no name")
    if cls.name in _VIEWS and _VIEWS[cls.name] is not cls:
        raise ValueError(f"two views are named {cls.name!r}: {_VIEWS[cls.name].__name__} and {cls.__name__}")
    _VIEWS[cls.name] = cls
    return cls


def register_tab(tab: Tab) -> Tab:
    if tab.id in _TABS and _TABS[tab.id] != tab:
        raise ValueError(f"two tabs have the id {tab.id!r}")
    _TABS[tab.id] = tab
    return tab


def discover() -> None:
    """Import every module of this package (each registers its views and tabs)."""
    global _DISCOVERED
    if _DISCOVERED:
        return
    import stm_vis_app.views as pkg

    for info in sorted(pkgutil.iter_modules(pkg.__path__), key=lambda i: i.name):
        if info.name != "registry":
            importlib.import_module(f"{pkg.__name__}.{info.name}")
    _DISCOVERED = True


def views() -> list[type[View]]:
    discover()
    return sorted(_VIEWS.values(), key=lambda v: (v.stage, v.order, v.name))


def tabs() -> list[Tab]:
    discover()
    return sorted(_TABS.values(), key=lambda t: t.order)


def views_of_tab(tab_id: str | None) -> list[type[View]]:
    return [v for v in views() if v.tab == tab_id]


def part_classes() -> list[type[Part]]:
    from stm_vis_app.session_state import CORE_PARTS

    out = list(CORE_PARTS)
    for t in tabs():
        out += [p for p in t.parts if p not in out]
    return out
