"""SVG ``<text>`` drawn in a single-stroke (Hershey) font: glyphs as pen lines.

The glyphs come from the ``Hershey-Fonts`` package (module ``HersheyFonts``, MIT licence): its
fonts (``futural``, ``timesr``, ``scripts``, ... :func:`font_names`) give every character as
polylines in font units (y down) with a left and right side bearing. Layout, as SVG 1.1 §10
does it for a single line of text:

* the characters of ``<text>`` and its ``<tspan>`` children in document order; white space as
  ``xml:space="default"``: newlines removed, tabs made spaces, leading and trailing spaces of
  the whole text trimmed, runs of spaces made one;
* ``x``, ``y`` (lists: the k-th value places the element's k-th character and starts a new
  chunk), ``dx``, ``dy`` (lists, shifts); each character advances the pen by its glyph's width
  (right − left bearing) times the scale;
* size: one em (``font-size``, px, inherited) is :data:`EM_UNITS` font units, the glyph's
  base line on the text's ``y``;
* ``text-anchor`` (start, middle, end) shifts each chunk by 0, ½ or all of its advance.

A character the font has no glyph for advances by the width of the font's space (a warning
counts them). ``<textPath>``: its characters are laid along the path (:func:`_on_path`): each
glyph's middle at its arc length (``startOffset`` plus the advances before it, ``dx`` added,
``text-anchor`` shifting the run by ½ or all of its advance), the glyph turned to the path's
tangent there and ``dy`` moving it along the normal; a glyph whose middle falls off the path
is not drawn (SVG 1.1 §10.13). Vertical text is not laid out (the characters are drawn on the
line).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

DEFAULT_FONT = "futural"
#: font units per em: the Hershey fonts' cap line to bottom line is 28 units (cap height 21),
#: so that a cap height of 21/32 em is near a sans-serif's (about 0.7 em)
EM_UNITS = 32.0


@lru_cache(maxsize=8)
def load_font(name: str):
    """The HersheyFonts font object for ``name`` (one of :func:`font_names`); ValueError for
    an unknown name."""
    from HersheyFonts import HersheyFonts

    font = HersheyFonts()
    if name not in font.default_font_names:
        raise ValueError(f"unknown Hershey font '{name}'; one of {', '.join(font.default_font_names)}")
    font.load_default_font(name)
    return font


def font_names() -> list[str]:
    from HersheyFonts import HersheyFonts

    return list(HersheyFonts().default_font_names)


@lru_cache(maxsize=4096)
def glyph(font_name: str, char: str):
    """(strokes, advance) of ``char`` in font units: strokes a tuple of (n, 2) arrays with x
    from the glyph's left bearing and y from the font's base line (y down); None when the
    font has no glyph for it."""
    font = load_font(font_name)
    glyphs = list(font.glyphs_for_text(char))
    if not glyphs:
        return None
    g = glyphs[0]
    base = font.render_options.base_line
    strokes = tuple(np.array([(x - g.left_offset, y - base) for x, y in s], dtype=float)
                    for s in g.strokes if len(s) >= 2)
    return strokes, float(g.char_width)


def collapse_spaces(chars: list) -> list:
    """``chars`` (each (char, info)) with SVG's default white-space handling applied."""
    out = []
    for ch, info in chars:
        if ch in "\n\r":
            continue
        if ch == "\t":
            ch = " "
        if ch == " " and (not out or out[-1][0] == " "):
            continue
        out.append((ch, info))
    while out and out[-1][0] == " ":
        out.pop()
    return out


def layout(chars: list, font_name: str) -> tuple[list, int]:
    """Pen lines of laid-out characters.

    chars : each (char, info) with info a dict: ``size`` (px), ``x``/``y`` (absolute position
    in user units or None), ``dx``/``dy`` (shift or 0), ``anchor`` ("start" | "middle" |
    "end"), ``key`` (anything: the caller's group, e.g. the colour). Returns ([(key, [(n, 2)
    polylines in user units, y down])], missing) — missing : characters without a glyph."""
    space = glyph(font_name, " ")
    space_advance = space[1] if space else EM_UNITS / 3.0
    pen_x = pen_y = 0.0
    chunks: list[list] = []
    missing = 0
    out = []
    runs = _path_runs(chars)
    for ch, info in chars:
        if info.get("path") is not None:
            run = runs.get(id(info["path"]))
            if run is not None:              # the first character of a <textPath>: lay it all
                del runs[id(info["path"])]
                placed, lost, end = _on_path(run, font_name, space_advance)
                out += placed
                missing += lost
                if end is not None:
                    pen_x, pen_y = end
                chunks.append([])
            continue
        new_chunk = not chunks
        if info.get("x") is not None:
            pen_x, new_chunk = float(info["x"]), True
        if info.get("y") is not None:
            pen_y, new_chunk = float(info["y"]), True
        pen_x += float(info.get("dx") or 0.0)
        pen_y += float(info.get("dy") or 0.0)
        if new_chunk:
            chunks.append([])
        scale = float(info["size"]) / EM_UNITS
        g = glyph(font_name, ch)
        if g is None:
            missing += ch != " "
            strokes, advance = (), space_advance
        else:
            strokes, advance = g
        placed = [s * scale + [pen_x, pen_y] for s in strokes]
        chunks[-1].append((info, placed, advance * scale, pen_x))
        pen_x += advance * scale
    for chunk in chunks:
        if not chunk:
            continue
        start = chunk[0][3]
        end = chunk[-1][3] + chunk[-1][2]
        anchor = chunk[0][0].get("anchor", "start")
        shift = {"middle": -(end - start) / 2.0, "end": -(end - start)}.get(anchor, 0.0)
        for info, placed, _, _ in chunk:
            if placed:
                out.append((info.get("key"), [p + [shift, 0.0] for p in placed]))
    return out, missing


def _path_runs(chars: list) -> dict:
    """The characters of each ``<textPath>`` (by ``id`` of its path tuple), in order."""
    runs: dict[int, list] = {}
    for ch, info in chars:
        if info.get("path") is not None:
            runs.setdefault(id(info["path"]), []).append((ch, info))
    return runs


def _on_path(run: list, font_name: str, space_advance: float) -> tuple[list, int, tuple | None]:
    """Pen lines of one ``<textPath>``'s characters ``run`` laid along its path (``info["path"]``
    = (chords (p, 2, 2), arc length at chord starts and the end (p + 1,), start offset), user
    units). Returns ([(key, polylines)], characters without a glyph, the end of the last glyph
    drawn or None)."""
    chords, cum, start = run[0][1]["path"]
    total = float(cum[-1])
    items, missing, advance_sum = [], 0, 0.0
    for ch, info in run:
        scale = float(info["size"]) / EM_UNITS
        g = glyph(font_name, ch)
        if g is None:
            missing += ch != " "
            g = ((), space_advance)
        items.append((info, g[0], g[1] * scale, scale, float(info.get("dx") or 0.0), float(info.get("dy") or 0.0)))
        advance_sum += g[1] * scale + float(info.get("dx") or 0.0)
    anchor = run[0][1].get("anchor", "start")
    pos = start + {"middle": -advance_sum / 2.0, "end": -advance_sum}.get(anchor, 0.0)
    normal_shift, out, end = 0.0, [], None
    for info, strokes, advance, scale, dx, dy in items:
        pos += dx
        normal_shift += dy
        mid = pos + advance / 2.0
        pos += advance
        if not (0.0 <= mid <= total) or not strokes:
            continue
        k = int(np.clip(np.searchsorted(cum, mid, side="right") - 1, 0, len(chords) - 1))
        a, b = chords[k]
        length = max(float(cum[k + 1] - cum[k]), 1e-300)
        point = a + (b - a) * ((mid - cum[k]) / length)
        u = (b - a) / length
        rot = np.array([[u[0], -u[1]], [u[1], u[0]]])          # glyph x along the tangent, y down = normal
        placed = [((s * scale - [advance / 2.0, -normal_shift]) @ rot.T) + point for s in strokes]
        out.append((info.get("key"), placed))
        end = tuple(point + u * (advance / 2.0))
    return out, missing, end
