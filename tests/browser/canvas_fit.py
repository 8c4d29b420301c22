"""What a Bokeh canvas holds, read from the page: what the DOM cannot show (titles, legends and
bands are painted inside the canvas, so a cut word there never widens the page).

For each figure (by its model name, through ``Bokeh.documents[…].get_model_by_name``): its
canvas size (``outer_width``/``outer_height``) and frame (``inner_width``; the frame's box from
the figure's view), its title's text and the width that text takes in the title's own font
(``CanvasRenderingContext2D.measureText``, the call Bokeh draws it with), and each legend's
box as its view laid it out (``Bokeh.index.find_one(figure).renderer_views``, BokehJS's view
tree: if a Bokeh upgrade renames it these tests fail, they do not pass silently).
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
  const out = {};
  for (const name of names) {
    let fig = null;
    for (const d of Bokeh.documents) { fig = fig || d.get_model_by_name(name); }
    const view = fig ? Bokeh.index.find_one(fig) : null;
    if (view == null) { out[name] = null; continue; }
    const f = view.frame.bbox;
    const t = fig.title;
    ctx.font = font(t);
    const legends = [...fig.center, ...fig.below, ...fig.above, ...fig.left, ...fig.right]
      .filter((m) => m.type === 'Legend')
      .map((l) => { const b = view.renderer_views.get(l).bbox;
                    return {visible: l.visible, entries: l.items.filter((i) => i.visible).length,
                            inside: fig.center.includes(l), x: b.x, y: b.y, w: b.width, h: b.height}; });
    out[name] = {width: fig.outer_width, height: fig.outer_height, inner: fig.inner_width,
                 frame: {x: f.x, y: f.y, w: f.width, h: f.height},
                 title: t ? t.text : '', titleFont: t ? font(t) : '', titleWidth: t && t.text ? ctx.measureText(t.text).width : 0,
                 legends};
  }
  return out;
}
"""


def canvases(page, names) -> dict:
    return page.evaluate(CANVAS_JS, list(names))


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
