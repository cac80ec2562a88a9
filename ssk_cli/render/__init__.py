"""Pictures of artifacts (matplotlib, Agg backend). One renderer per artifact kind.

A renderer is ``render_<kind>(artifact, **options) -> matplotlib.figure.Figure``; it must
accept and ignore options it does not use. Common options: ``pen_up`` (bool, draw pen-up
moves dashed), ``view`` (str, kind-specific: e.g. ``"3d"``, ``"uv"``, ``"top"``),
``title`` (str), ``raw`` (bool, a run's force unsmoothed). Shared looks (legends, fixed colour
ranges, upright 3-D labels) live in ``render/style.py``.
"""

from __future__ import annotations

import importlib
import io

from ..errors import UsageError

#: artifact kind -> "module:function"
RENDERERS = {
    "strokes": "ssk_cli.render.drawing:render_strokes",
    "points": "ssk_cli.render.drawing:render_points",
    "surface": "ssk_cli.render.surface:render_surface",
    "uv": "ssk_cli.render.mapping:render_uv",
    "poses": "ssk_cli.render.mapping:render_poses",
    "reach": "ssk_cli.render.reach:render_reach",
    "plan": "ssk_cli.render.plan:render_plan",
    "run": "ssk_cli.render.run:render_run",
}


#: artifact kind -> the views its renderer draws (the first is the default)
VIEWS = {
    "strokes": ("paper",), "points": ("paper",), "surface": ("3d",), "uv": ("conformal", "area"),
    "poses": ("3d", "uv"), "reach": ("top", "3d"), "plan": ("top", "3d", "uv", "front"), "run": ("3d", "uv", "force"),
}


def _resolve(table: dict, kind: str, what: str):
    target = table.get(kind)
    if target is None:
        raise UsageError(f"cannot {what} an artifact of kind '{kind}' (can: {', '.join(sorted(table))})")
    module, func = target.split(":")
    try:
        return getattr(importlib.import_module(module), func)
    except (ImportError, AttributeError):
        raise UsageError(f"{what} of '{kind}' artifacts is not available in this ssk build") from None


def figure(art, **options):
    """A matplotlib Figure showing ``art``."""
    import matplotlib

    matplotlib.use("Agg")
    view = options.get("view")
    allowed = VIEWS.get(art.kind, ())
    if view is not None:
        if view.lower() not in allowed:
            raise UsageError(f"`view` {view} does not apply to {art.kind} artifacts; use one of: {', '.join(allowed)}")
        options = {**options, "view": view.lower()}  # renderers compare lower-case names
    return _resolve(RENDERERS, art.kind, "render")(art, **options)


def png_bytes(art, dpi: int = 150, **options) -> bytes:
    """The PNG bytes of :func:`figure`."""
    import matplotlib.pyplot as plt

    fig = figure(art, **options)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight", metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()
