"""Interactive 3-D views of artifacts in one self-contained HTML page (``ssk view``).

``page(art) -> str`` for the kinds in :data:`VIEWABLE`: the wall mesh, the drawing by layer,
pen-up moves, base visits (footprint, heading, order, lift, coverage circle) and the ink
coloured by pen force; the legend toggles each layer and each base. The page inlines plotly.js
(from the ``plotly`` package installed with ssk) and loads nothing from the network.
"""

from __future__ import annotations

from ..errors import UsageError

#: the artifact kinds ``ssk view`` shows
VIEWABLE = ("uv", "poses", "plan", "run")


def page(art, *, title: str | None = None) -> str:
    """The HTML text of the interactive view of ``art`` (a uv, poses, plan or run artifact)."""
    from .kinds import SCENES
    from .document import html_page

    builder = SCENES.get(art.kind)
    if builder is None:
        raise UsageError(f"ssk view shows {', '.join(VIEWABLE)} artifacts, not '{art.kind}'; "
                         f"use ssk render for a picture of it")
    head, traces, toward = builder(art)
    return html_page(title or head, traces, toward=toward)
