"""Accessibility helpers shared by the views: names for inputs whose visible label is elsewhere.

Several inputs sit beside a slider or under a text pane that says what they are (the typed value
of "M per stage [kg]", "Load a design (JSON):"). Bokeh draws a widget's ``title`` as a real
``<label for="input">`` inside the widget's shadow root, so such an input gets its title, and
:data:`HIDDEN_LABEL_CSS` keeps that label out of sight (the common "visually hidden" pattern:
screen readers read it, the layout does not change). tests/browser/test_accessibility.py runs
axe-core over every tab; docs/ACCESSIBILITY.md lists what Bokeh itself still causes.
"""

from __future__ import annotations

#: A widget stylesheet that hides its own ``<label>`` from sight only.
HIDDEN_LABEL_CSS = """
label { position: absolute !important; width: 1px !important; height: 1px !important; padding: 0 !important;
        margin: -1px !important; overflow: hidden !important; clip: rect(0, 0, 0, 0) !important;
        white-space: nowrap !important; border: 0 !important; }
"""

#: Bokeh's "danger" button is white on #d9534f (3.96:1, below WCAG AA's 4.5:1 for its 13 px text);
#: this red keeps the meaning at 6.5:1.
DANGER_BUTTON_CSS = """
.bk-btn-danger { background-color: #b02a37; border-color: #b02a37; color: #ffffff; }
.bk-btn-danger:hover, .bk-btn-danger:focus { background-color: #8f1f2b; border-color: #8f1f2b; }
"""


def hidden_label(text: str, stylesheets=()) -> dict:
    """Widget keywords giving an input the accessible name ``text`` without a visible label."""
    return {"label": text, "stylesheets": [*stylesheets, HIDDEN_LABEL_CSS]}
