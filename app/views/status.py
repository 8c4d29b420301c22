"""Machine-readable update status for tests and benchmarks (see app/README_TESTING.md)."""

from __future__ import annotations

import panel as pn

VIEWS = ("bode", "surface", "peaks", "keys")


class StatusView:
    def __init__(self, state):
        self.drawn = {v: -1 for v in VIEWS}
        self.pane = pn.pane.HTML("", css_classes=["app-status"], sizing_mode="stretch_width", margin=(8, 8),
                                 styles={"font-size": "11px", "color": "#57606a"})
        self.state = state

    def mark(self, *views: str, render: bool = True) -> None:
        """Note ``views`` drawn at the current revision; ``render=False`` defers the text to
        the next :meth:`render` (one pane update, not one per view)."""
        for v in views:
            self.drawn[v] = self.state.revision
        if render:
            self.render()

    @property
    def busy(self) -> bool:
        return any(r != self.state.revision for r in self.drawn.values())

    def render(self) -> None:
        s = self.state
        busy = "true" if self.busy else "false"
        text = "updating…" if self.busy else "up to date"
        attrs = " ".join(f'data-{v}="{self.drawn[v]}"' for v in VIEWS)
        self.pane.object = (
            f'<span class="app-status-inner" data-revision="{s.revision}" {attrs} '
            f'data-errors="{s.error_count}" data-busy="{busy}">{text} · revision {s.revision}</span>'
        )
