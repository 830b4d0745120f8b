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
