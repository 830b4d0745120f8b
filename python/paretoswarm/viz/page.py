"""The pieces of the offline HTML pages (`viewer`, `front_viewer`): the page around the
figures, figures as HTML, data for the page's scripts, and the output rule.

Robot names come from input files. In the HTML they are escaped (`html.escape`); in
plotly's labels, which plotly reads as HTML too, escaped for plotly (`plotly_text`); in a
script they are JSON with ``<``, ``>`` and ``&`` written as ``\\u`` escapes, so no name can
end the script element or start a tag (`script_json`).
"""

from __future__ import annotations

import html
import json
from pathlib import Path

from ..errors import InvalidInputError

STYLE = """body{font-family:sans-serif;margin:1em} table{border-collapse:collapse;margin-top:1em}
td,th{border:1px solid #ccc;padding:2px 8px;text-align:right}"""

PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<style>{style}</style></head>
<body>{body}
<script>
{script}
</script></body></html>
"""

#: Keeps ``window.paretoswarm.frame`` on the time step the scene shows (while playing, and
#: when the slider is dragged) and ``animating`` true while an animation runs.
TRACK_FRAME_JS = """function trackFrame(div, state) {
  state.animating = false;
  div.on("plotly_animatingframe", function (e) { state.frame = Number(e.name); });
  div.on("plotly_sliderchange", function (e) { state.frame = Number(e.step.label); });
  div.on("plotly_animating", function () { state.animating = true; });
  div.on("plotly_animated", function () { state.animating = false; });
  div.on("plotly_animationinterrupted", function () { state.animating = false; });
}"""

#: The scene's animation frames, made in the page from the positions it holds (robots x
#: steps x 3 metres), not written out per step: a frame per step for the robots' trace(s):
#: one trace per robot, or one trace of all robots (marked ``meta: "all robots"``) for a
#: large fleet. ``firstTraces`` puts the robots of a newly chosen plan at its step 0.
PLAN_FRAMES_JS = """function robotTraces(div) {
  var combined = div.data[1].meta === "all robots", three = div.data[1].type === "scatter3d";
  return {combined: combined, three: three};
}
function at(kind, pos, t, robots) {
  var x = [], y = [], z = [];
  robots.forEach(function (r) { x.push(pos[r][t][0]); y.push(pos[r][t][1]); z.push(pos[r][t][2]); });
  return kind.three ? {type: "scatter3d", x: x, y: y, z: z} : {type: "scatter", x: x, y: y};
}
function planFrames(div, pos) {
  var kind = robotTraces(div), all = pos.map(function (_, r) { return r; }), out = [];
  for (var t = 0; t < pos[0].length; t++) {
    if (kind.combined) {
      out.push({name: String(t), traces: [1], data: [at(kind, pos, t, all)]});
    } else {
      out.push({name: String(t), traces: all.map(function (r) { return r + 1; }),
                data: all.map(function (r) { return at(kind, pos, t, [r]); })});
    }
  }
  return out;
}
function firstTraces(div, pos) {
  var kind = robotTraces(div), all = pos.map(function (_, r) { return r; });
  return div.data.map(function (trace, k) {
    if (k === 0) return trace;
    return Object.assign({}, trace, at(kind, pos, 0, kind.combined ? all : [k - 1]));
  });
}"""

#: The positions (metres, robots x steps x 3, rounded to 4 decimals) of cells sent as
#: base64 of little-endian 16-bit integers (32-bit where a coordinate needs it), x, y, z per
#: robot per step: a page of a large plan is written in milliseconds instead of seconds of
#: JSON, and is smaller.
CELL_POSITIONS_JS = """function cellPositions(b64, bits, robots, steps, origin, size) {
  var bin = atob(b64), view = new DataView(new ArrayBuffer(bin.length)), out = [], bytes = bits / 8;
  for (var i = 0; i < bin.length; i++) view.setUint8(i, bin.charCodeAt(i));
  function metres(k, axis) {
    var cell = bits === 16 ? view.getInt16(bytes * k, true) : view.getInt32(bytes * k, true);
    return Math.round((origin[axis] + cell * size[axis]) * 1e4) / 1e4;
  }
  for (var r = 0, k = 0; r < robots; r++) {
    var robot = [];
    for (var t = 0; t < steps; t++, k += 3) robot.push([metres(k, 0), metres(k + 1, 1), metres(k + 2, 2)]);
    out.push(robot);
  }
  return out;
}"""


def cells_bits(cells) -> int:
    """16 when every coordinate of ``cells`` fits a 16-bit integer, else 32."""
    return 16 if cells.size == 0 or (cells.min() >= -(1 << 15) and cells.max() < 1 << 15) else 32


def cells_base64(cells) -> str:
    """(robots, steps, 3) integer cells as `CELL_POSITIONS_JS` reads them (`cells_bits`)."""
    import base64

    import numpy as np

    dtype = "<i2" if cells_bits(cells) == 16 else "<i4"
    return base64.b64encode(np.ascontiguousarray(cells, dtype=dtype).tobytes()).decode("ascii")


_SCRIPT_SAFE = str.maketrans({"<": "\\u003c", ">": "\\u003e", "&": "\\u0026"})


def script_json(value) -> str:
    """``value`` as JSON that can stand inside a ``<script>`` element whatever its strings
    hold (``</script>``, ``<!--``); non-ASCII is escaped too, U+2028 and U+2029 included."""
    return json.dumps(value, allow_nan=False, separators=(",", ":")).translate(_SCRIPT_SAFE)


def plotly_text(text: str) -> str:
    """``text`` for a plotly label (legend, hover, title, 2D marker text): ``&``, ``<`` and
    ``>`` escaped. Not quotes: plotly decodes only a few named entities, not ``&quot;``."""
    return html.escape(text, quote=False)


def figure_html(fig, div_id: str, with_plotlyjs: bool) -> str:
    """The figure as a ``<div>`` and its script; with ``with_plotlyjs`` plotly's JavaScript
    is embedded before it (once per page: the page works offline)."""
    return fig.to_html(include_plotlyjs=with_plotlyjs, full_html=False, div_id=div_id, auto_play=False)


def page(title: str, body: str, script: str, style: str = "") -> str:
    """The whole page; ``title`` is text (escaped here), ``body`` HTML, ``script`` JavaScript."""
    return PAGE.format(title=html.escape(title), style=STYLE + style, body=body, script=script)


def check_html_path(out: str | Path) -> Path:
    out = Path(out)
    if out.suffix.lower() not in (".html", ".htm"):
        raise InvalidInputError(f"{out}: the viewer is an .html file")
    return out
