"""One self-contained HTML page around a plotly figure: plotly.js inlined, no network.

plotly.js comes from the ``plotly`` PyPI package installed with ssk (its bundled
``package_data/plotly.min.js``; only that file is used, not plotly's Python API). The page
records what went wrong on it in ``<pre id="ssk-status">`` (``data-state`` = ``loading``,
``ready`` or ``error``; the text lists script errors and ``console.error`` calls), so that a
headless browser's ``--dump-dom`` tells whether the page worked.
"""

from __future__ import annotations

import html
import importlib.util
import json
from pathlib import Path

from ..errors import SskError

_COLLECTOR = """
window.__sskErrors = [];
(function () {
  function note(text) { window.__sskErrors.push(String(text)); var s = document.getElementById('ssk-status');
    if (s) { s.dataset.state = 'error'; s.textContent = window.__sskErrors.join('\\n'); } }
  window.addEventListener('error', function (e) { note('error: ' + (e.message || e.type)); });
  window.addEventListener('unhandledrejection', function (e) { note('rejected: ' + e.reason); });
  var original = console.error;
  console.error = function () { note('console.error: ' + Array.prototype.join.call(arguments, ' '));
    return original.apply(console, arguments); };
})();
"""

_START = """
(function () {
  var fig = __FIGURE__;
  var status = document.getElementById('ssk-status');
  if (typeof Plotly === 'undefined') { console.error('plotly.js did not load'); return; }
  Plotly.newPlot('ssk-plot', fig.data, fig.layout, {responsive: true, displaylogo: false,
      scrollZoom: true, modeBarButtonsToRemove: ['toImage']}).then(function (gd) {
    var gl = document.querySelectorAll('#ssk-plot canvas').length;
    var nogl = /WebGL is not supported/i.test(document.getElementById('ssk-plot').textContent);
    if (nogl) { console.error('no WebGL in this browser'); }
    if (!window.__sskErrors.length) { status.dataset.state = 'ready';
      status.textContent = 'ready: ' + gd.data.length + ' traces, ' + gl + ' canvases'; }
  }).catch(function (e) { console.error('plotting failed: ' + e); });
})();
"""


def plotly_js() -> str:
    """The text of plotly.min.js bundled with the installed ``plotly`` package."""
    spec = importlib.util.find_spec("plotly")
    if spec is None or not spec.submodule_search_locations:
        raise SskError("ssk view needs the 'plotly' package (it ships plotly.js); reinstall ssk with `make install`")
    path = Path(next(iter(spec.submodule_search_locations))) / "package_data" / "plotly.min.js"
    if not path.is_file():
        raise SskError(f"the plotly package has no {path.name} at {path.parent}; reinstall it (pip install plotly)")
    return path.read_text(encoding="utf-8")


def _script_safe(text: str) -> str:
    """``text`` that cannot end the <script> element it is inlined in."""
    return text.replace("</", "<\\/")


def camera_eye(toward) -> dict:
    """Plotly camera eye looking at the scene from the side ``toward`` (3,) points to (the robot's
    side of the wall), a little from above; the default view when None."""
    import numpy as np

    d = np.zeros(2) if toward is None else np.asarray(toward, float)[:2]
    norm = float(np.hypot(*d))
    d = np.array([-1.0, -1.0]) / np.sqrt(2) if norm < 1e-9 else d / norm
    c, s = np.cos(np.radians(35.0)), np.sin(np.radians(35.0))     # a little from one side: depth shows
    d = np.array([c * d[0] - s * d[1], s * d[0] + c * d[1]])
    return {"x": round(2.2 * float(d[0]), 3), "y": round(2.2 * float(d[1]), 3), "z": 0.9}


def layout(title: str, toward=None) -> dict:
    """The figure layout: a 3-D scene at true scale, axes in metres, legend that toggles;
    the camera looks from the side ``toward`` points to."""
    axis = {"backgroundcolor": "#f4f4f4", "gridcolor": "#dddddd", "showbackground": True}
    return {
        "title": {"text": html.escape(title), "x": 0.01, "font": {"size": 15}},
        "paper_bgcolor": "#ffffff",
        "margin": {"l": 0, "r": 0, "t": 48, "b": 0},
        "scene": {"aspectmode": "data", "xaxis": {**axis, "title": {"text": "x (m)"}},
                  "yaxis": {**axis, "title": {"text": "y (m)"}}, "zaxis": {**axis, "title": {"text": "z (m)"}},
                  "camera": {"eye": camera_eye(toward)}},
        "legend": {"title": {"text": "click to show or hide; double-click to show one"}, "x": 0.0, "y": 0.95,
                   "bgcolor": "rgba(255,255,255,0.8)", "itemsizing": "constant"},
        "uirevision": "ssk",
    }


def html_page(title: str, traces: list[dict], *, toward=None, js: str | None = None) -> str:
    """The whole HTML document for ``traces`` under ``title``, seen from the side ``toward``."""
    fig_layout = layout(title, toward)
    eye = fig_layout["scene"]["camera"]["eye"]
    for trace in traces:     # light the wall from the camera's side
        if trace.get("type") == "mesh3d":
            trace["lightposition"] = {k: 1e5 * eye[k] for k in ("x", "y", "z")}
    figure = json.dumps({"data": traces, "layout": fig_layout}, separators=(",", ":"), allow_nan=False)
    script = _START.replace("__FIGURE__", _script_safe(figure))
    library = _script_safe(plotly_js() if js is None else js)
    return (
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
        f"<title>{html.escape(title)}</title>\n"
        "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
        "<style>html,body{margin:0;height:100%;font-family:sans-serif}"
        "#ssk-plot{width:100vw;height:100vh}#ssk-status{display:none}</style>\n"
        f"<script>{_COLLECTOR}</script>\n<script>{library}</script>\n</head><body>\n"
        "<div id=\"ssk-plot\"></div>\n<pre id=\"ssk-status\" data-state=\"loading\"></pre>\n"
        f"<script>{script}</script>\n</body></html>\n"
    )
