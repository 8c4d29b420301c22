"""What a Bokeh canvas holds, read from the page: what the DOM cannot show (titles, legends, tick
labels and bands are painted inside the canvas, so a cut word there never widens the page). The
one place the browser tests read Bokeh's canvases from.

For each figure (by its model name, through ``Bokeh.documents[…].get_model_by_name``, or every
drawn figure of the page): its canvas size (``outer_width``/``outer_height``), the plot's box and
its frame's box from the figure's view, its title's text and the width that text takes in the
title's own font (``CanvasRenderingContext2D.measureText``, the call Bokeh draws it with), each
legend's box as its view laid it out, and each axis's tick labels as BokehJS places them.

The views come from BokehJS's view tree (``Bokeh.index.find_one(figure).renderer_views``). The
tick labels come from the axis view's own drawing step (``AxisView._draw_major_labels``, run with
its labels' ``paint`` replaced by a note of what would be painted): the same positions, the same
labelling policy (Bokeh's default ``AllLabels`` draws every label, overlapping or not) and the same
shift that keeps the first and the last label inside the canvas. If a Bokeh upgrade renames any
of these, the reading fails with a JavaScript error: these tests fail, they do not pass silently.
"""

from __future__ import annotations

CANVAS_JS = """
(names) => {
  const ctx = document.createElement('canvas').getContext('2d');
  const font = (m) => {
    const size = typeof m.text_font_size === 'string' ? m.text_font_size : (m.text_font_size && m.text_font_size.value);
    const face = typeof m.text_font === 'string' ? m.text_font : (m.text_font && m.text_font.value);
    const style = typeof m.text_font_style === 'string' ? m.text_font_style : (m.text_font_style && m.text_font_style.value);
    return `${style} ${size} ${face}`;
  };
  const box = (b) => ({x: b.x, y: b.y, w: b.width, h: b.height, left: b.left, right: b.right, top: b.top, bottom: b.bottom});
  // A label's text: a TextBox's own, or base^exponent for a log axis's 10² (Bokeh's BaseExpo).
  const text = (l) => typeof l.text === 'string' ? l.text : (l.base && l.expo) ? `${text(l.base)}^${text(l.expo)}` : String(l);
  // The tick labels one axis view paints: its own drawing step with each label's paint noted, not done.
  const tickLabels = (av) => {
    const painted = [];
    const draw = av._draw_oriented_labels;
    av._draw_oriented_labels = function (c, labels, ...rest) {
      for (const item of labels.items) item.paint = function () { painted.push(this); };
      return draw.call(this, c, labels, ...rest);
    };
    try { av._draw_major_labels(null, av.extents, av.tick_coords); } finally { delete av._draw_oriented_labels; }
    return painted.map((l) => ({text: text(l), ...box(l.bbox())}));
  };
  const figures = [];
  if (names == null) {
    for (const d of Bokeh.documents) for (const m of d._all_models.values())
      if (m.type === 'Figure' && m.name && Bokeh.index.find_one(m)) figures.push(m);
  } else {
    for (const name of names) {
      let fig = null;
      for (const d of Bokeh.documents) { fig = fig || d.get_model_by_name(name); }
      figures.push(fig || name);
    }
  }
  const out = {};
  for (const fig of figures) {
    const name = typeof fig === 'string' ? fig : fig.name;
    const view = typeof fig === 'string' ? null : Bokeh.index.find_one(fig);
    if (view == null) { out[name] = null; continue; }
    const el = view.el;
    const t = fig.title;
    ctx.font = t ? font(t) : '';
    const sides = {center: fig.center, below: fig.below, above: fig.above, left: fig.left, right: fig.right};
    const legends = [], axes = [];
    for (const [side, models] of Object.entries(sides)) for (const m of models) {
      const v = view.renderer_views.get(m);
      if (m.type === 'Legend') {
        legends.push({side, visible: m.visible, entries: m.items.filter((i) => i.visible).length,
                      inside: side === 'center', ...box(v.bbox)});
      } else if (m.type.endsWith('Axis') && m.visible && v && v.is_renderable) {
        axes.push({side, label: typeof m.axis_label === 'string' ? m.axis_label : '', labels: tickLabels(v)});
      }
    }
    const r = el.getBoundingClientRect();
    out[name] = {width: fig.outer_width, height: fig.outer_height, inner: fig.inner_width,
                 shown: r.width > 0 && r.height > 0 && el.checkVisibility({checkOpacity: true, checkVisibilityCSS: true}),
                 plot: box(view.bbox), frame: box(view.frame.bbox),
                 title: t ? t.text : '', titleFont: t ? font(t) : '', titleWidth: t && t.text ? ctx.measureText(t.text).width : 0,
                 legends, axes};
  }
  return out;
}
"""


def canvases(page, names=None) -> dict:
    """The canvases of the figures named ``names`` (None for a name not drawn), or of every
    figure of the page that BokehJS has a view for (``names`` None)."""
    return page.evaluate(CANVAS_JS, None if names is None else list(names))


def canvas_problems(page, names) -> list[str]:
    """What is cut or covered inside the canvases of ``names``: a title wider than the frame it
    stands over, a shown legend reaching past the canvas or lying over the frame (the curves),
    a figure not drawn."""
    found = []
    for name, c in canvases(page, names).items():
        if c is None:
            found.append(f"{name}: not drawn")
            continue
        if c["titleWidth"] > c["inner"]:
            found.append(f"{name}: title {c['title']!r} is {c['titleWidth']:.0f} px in {c['titleFont']}, "
                         f"the frame {c['inner']} px")
        fr = c["frame"]
        for lg in c["legends"]:
            if not lg["visible"] or not lg["entries"]:
                continue
            # 1 px: sub-pixel text metrics
            if lg["x"] < -1 or lg["y"] < -1 or lg["x"] + lg["w"] > c["width"] + 1 or lg["y"] + lg["h"] > c["height"] + 1:
                found.append(f"{name}: legend {lg} reaches past the {c['width']}×{c['height']} canvas")
            overlap_x = min(lg["x"] + lg["w"], fr["x"] + fr["w"]) - max(lg["x"], fr["x"])
            overlap_y = min(lg["y"] + lg["h"], fr["y"] + fr["h"]) - max(lg["y"], fr["y"])
            if overlap_x > 1 and overlap_y > 1:
                found.append(f"{name}: legend {lg} lies over the frame {fr} (the curves)")
    return found


#: Two tick labels of one axis overlap when their boxes share more than this [px] in both
#: directions; a label is cut when it reaches more than this past the canvas. 0.5 px: sub-pixel
#: text metrics (a box's edges fall between pixels), well under one glyph's ~6 px.
TICK_SLACK_PX = 0.5


def tick_label_problems(canvas: dict, name: str = "") -> list[str]:
    """Tick labels of one figure (an entry of :func:`canvases`) that overlap another label of
    their axis or reach past the canvas."""
    found = []
    w, h = canvas["width"], canvas["height"]
    for axis in canvas["axes"]:
        labels = axis["labels"]
        where = f"{name}: {axis['side']} axis {axis['label']!r}"
        for lb in labels:
            if (lb["left"] < -TICK_SLACK_PX or lb["top"] < -TICK_SLACK_PX
                    or lb["right"] > w + TICK_SLACK_PX or lb["bottom"] > h + TICK_SLACK_PX):
                found.append(f"{where}: tick label {lb['text']!r} {lb} reaches past the {w}×{h} canvas")
        for i, a in enumerate(labels):
            for b in labels[i + 1:]:
                ox = min(a["right"], b["right"]) - max(a["left"], b["left"])
                oy = min(a["bottom"], b["bottom"]) - max(a["top"], b["top"])
                if ox > TICK_SLACK_PX and oy > TICK_SLACK_PX:
                    found.append(f"{where}: tick labels {a['text']!r} and {b['text']!r} overlap by {ox:.1f}×{oy:.1f} px")
    return found
