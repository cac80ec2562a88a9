"""``ssk view``: an interactive 3-D page of a uv, poses, plan or run artifact."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .common import app, echo_err, quiet, read_artifact, text_option, write_output


@app.command()
def view(
    artifact: str = typer.Argument(..., help="uv, poses, plan or run artifact (.h5) or '-' for stdin"),
    output: str = typer.Option(..., "-o", "--output", metavar="PATH", help="HTML file to write"),
    title: Optional[str] = typer.Option(None, "--title", metavar="TEXT",
                                        help="page title (default: a summary of the artifact)"),
):
    """Write one self-contained HTML page (no network) with an interactive 3-D view: the wall, the
    drawing by layer, pen-up moves, base visits and the ink coloured by force. Open it in a browser:
    drag to orbit, scroll to zoom, click the legend to show or hide a layer or a base."""
    from .. import artifacts as A
    from .. import view as V
    from ..errors import UsageError

    if output != "-" and Path(output).suffix.lower() not in (".html", ".htm"):
        raise UsageError(f"view writes an HTML page: give an output ending in .html, not '{output}'")
    art, _ = read_artifact(artifact, tuple(A.KINDS[k] for k in V.VIEWABLE))
    text = V.page(art, title=None if title is None else text_option(title))
    where = write_output(text.encode("utf-8"), output)
    if not quiet():
        echo_err(f"ssk: view of {art.schema} ({len(text) / 1e6:.1f} MB) -> {where}")
