"""Every input of every tab has a name a screen reader can read (the browser test runs axe-core
over the rendered page; this one finds an unnamed input without a browser)."""

from __future__ import annotations

import panel as pn

from stm_vis_app import a11y
from stm_vis_app.views import registry

NAMED = (pn.widgets.TextInput, pn.widgets.FloatInput, pn.widgets.IntInput, pn.widgets.Select, pn.widgets.FileInput,
         pn.widgets.MultiChoice, pn.widgets.TextAreaInput)


def test_every_input_on_every_tab_has_a_name(page):
    for tab in registry.tabs():
        page.open_tab(tab.id)
    unnamed = [(type(w).__name__, w.css_classes) for w in page.root.select(pn.widgets.Widget)
               if isinstance(w, NAMED) and not (w.name or "").strip()]
    assert unnamed == []


def test_a_hidden_label_names_the_input_and_hides_only_its_label():
    kw = a11y.hidden_label("K [N/m] (typed)", stylesheets=["x"])
    box = pn.widgets.FloatInput(value=1.0, **kw)
    assert box.get_root().title == "K [N/m] (typed)"  # Bokeh renders the title as <label for="input">
    assert kw["stylesheets"] == ["x", a11y.HIDDEN_LABEL_CSS]
    assert a11y.HIDDEN_LABEL_CSS.lstrip().startswith("label {") and "clip: rect(0, 0, 0, 0)" in a11y.HIDDEN_LABEL_CSS
