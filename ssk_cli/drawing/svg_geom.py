"""SVG attribute values: lengths with units, transform lists, viewBox/preserveAspectRatio,
colours and ``style`` declarations. Affine maps are 3×3 numpy arrays acting on column
vectors (x, y, 1); SVG's ``matrix(a b c d e f)`` is [[a, c, e], [b, d, f], [0, 0, 1]]."""

from __future__ import annotations

import math
import re

import numpy as np

from .svg_colors import NAMED_COLORS
from .svg_path import NUMBER, NUMBER_RE

# CSS absolute units in px (96 px per inch); em/ex use the CSS default font size of 16 px
UNIT_PX = {"": 1.0, "px": 1.0, "in": 96.0, "cm": 96.0 / 2.54, "mm": 96.0 / 25.4,
           "q": 96.0 / 101.6, "pt": 96.0 / 72.0, "pc": 16.0, "em": 16.0, "ex": 8.0}
_LENGTH_RE = re.compile(rf"\s*({NUMBER})\s*([a-zA-Z]*|%)\s*")
_TRANSFORM_RE = re.compile(r"\s*,?\s*(matrix|translate|scale|rotate|skewX|skewY)\s*\(([^)]*)\)\s*,?")
_TRANSFORM_ARGS = {"matrix": (6,), "translate": (1, 2), "scale": (1, 2), "rotate": (1, 3),
                   "skewX": (1,), "skewY": (1,)}
_ALIGNS = {"none", "xminymin", "xmidymin", "xmaxymin", "xminymid", "xmidymid", "xmaxymid",
           "xminymax", "xmidymax", "xmaxymax"}
_HEX_RE = re.compile(r"#([0-9a-fA-F]{3,8})")
_RGB_RE = re.compile(r"rgba?\(\s*([^)]*)\)", re.IGNORECASE)
_HSL_RE = re.compile(r"hsla?\(\s*([^)]*)\)", re.IGNORECASE)
_URL_RE = re.compile(r"url\(\s*[^)]*\)\s*(.*)", re.IGNORECASE)

IDENTITY = np.eye(3)
IDENTITY.setflags(write=False)     # shared: never modified in place


class ValueSyntaxError(ValueError):
    """An attribute value that does not follow its SVG grammar."""


# ----------------------------------------------------------------------------------------
def parse_length(text: str, reference: float, font_size: float = 16.0) -> float:
    """A length or coordinate → user units. ``reference`` is what 100 % means (user units);
    ``font_size`` (px) what 1 em means (1 ex = ½ em).

    Accepts a number with an optional unit px, in, cm, mm, Q, pt, pc, em, ex or %."""
    try:
        value = float(text)            # the common case: a bare number
        if math.isfinite(value) and "_" not in text:
            return value
    except ValueError:
        pass
    m = _LENGTH_RE.fullmatch(text)     # also refuses Python-only spellings: nan, inf, 1_0
    if m is None:
        raise ValueSyntaxError(f"'{text}' is not a length")
    value, unit = float(m.group(1)), m.group(2).lower()
    if unit == "%":
        return value / 100.0 * reference
    if unit in ("em", "ex"):
        return value * font_size * (1.0 if unit == "em" else 0.5)
    if unit not in UNIT_PX:
        raise ValueSyntaxError(f"'{text}' has the unknown unit '{m.group(2)}'")
    return value * UNIT_PX[unit]


_FONT_KEYWORDS = {"xx-small": 9.0, "x-small": 10.0, "small": 13.0, "medium": 16.0, "large": 18.0,
                  "x-large": 24.0, "xx-large": 32.0, "xxx-large": 48.0}


def parse_font_size(text: str, parent: float) -> float:
    """A ``font-size`` value → px, relative to the parent's ``parent`` px (em, %, larger,
    smaller); CSS absolute keywords as the CSS 2 table (medium = 16 px)."""
    t = text.strip().lower()
    if t in _FONT_KEYWORDS:
        return _FONT_KEYWORDS[t]
    if t == "larger":
        return parent * 1.2
    if t == "smaller":
        return parent / 1.2
    value = parse_length(t, parent, parent)
    if not math.isfinite(value) or value < 0:
        raise ValueSyntaxError(f"'{text}' is not a font size")
    return value


_CSS_ANGLE_RE = re.compile(r"([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)(deg|grad|rad|turn|px)\b")
_CSS_ANGLE = {"deg": 1.0, "grad": 0.9, "rad": 180.0 / math.pi, "turn": 360.0, "px": 1.0}


def parse_css_transform(text: str) -> np.ndarray:
    """A CSS ``transform`` value (as in ``style="transform: rotate(45deg)"``) → (3, 3):
    the SVG functions with CSS units (deg, grad, rad, turn on angles; px on lengths)."""
    t = text.strip()
    if t == "none":
        return IDENTITY
    t = _CSS_ANGLE_RE.sub(lambda m: repr(float(m.group(1)) * _CSS_ANGLE[m.group(2)]), t)
    t = re.sub(r"\b(translateX)\(([^)]*)\)", r"translate(\2 0)", t)
    t = re.sub(r"\b(translateY)\(([^)]*)\)", r"translate(0 \2)", t)
    t = re.sub(r"\b(scaleX)\(([^)]*)\)", r"scale(\2 1)", t)
    t = re.sub(r"\b(scaleY)\(([^)]*)\)", r"scale(1 \2)", t)
    t = re.sub(r"\bskew\(([^,)]*)\)", r"skewX(\1)", t)
    return parse_transform(t)


_ORIGIN_X = {"left": 0.0, "center": 0.5, "right": 1.0}
_ORIGIN_Y = {"top": 0.0, "center": 0.5, "bottom": 1.0}


def parse_transform_origin(text: str, viewport: tuple[float, float], font_size: float = 16.0) -> tuple[float, float]:
    """A ``transform-origin`` value (one or two of: length, %, left/center/right,
    top/center/bottom; a third z value ignored) → the point (x, y) in user units; % and
    keywords of the viewport (``transform-box: view-box``, the SVG default)."""
    words = text.replace(",", " ").split()[:2]
    if not words:
        raise ValueSyntaxError(f"'{text}' is not a transform origin")
    if len(words) == 1:
        words.append("center")
    a, b = (w.lower() for w in words)
    if a in _ORIGIN_Y and a not in _ORIGIN_X or b in _ORIGIN_X and b not in _ORIGIN_Y:
        a, b = b, a                     # "top left", "bottom right"
    vw, vh = viewport

    def one(word, keywords, ref):
        if word in keywords:
            return keywords[word] * ref
        return parse_length(word, ref, font_size)

    return one(a, _ORIGIN_X, vw), one(b, _ORIGIN_Y, vh)


def length_unit(text: str) -> str:
    """The unit suffix of a length ('' for a bare number, '%' for percentages)."""
    m = _LENGTH_RE.fullmatch(text)
    return m.group(2).lower() if m else ""


def parse_numbers(text: str) -> list[float]:
    """Every number in a whitespace/comma-separated list (viewBox, points)."""
    return [float(t) for t in NUMBER_RE.findall(text)]


_LIST_ITEM_RE = re.compile(rf"[\s,]*({NUMBER})")


def number_list_prefix(text: str) -> tuple[list[float], bool]:
    """The numbers of a whitespace/comma-separated list up to its first error (SVG's error
    handling for ``points``), and whether the whole list was read."""
    out, pos = [], 0
    while True:
        m = _LIST_ITEM_RE.match(text, pos)
        if m is None:
            break
        out.append(float(m.group(1)))
        pos = m.end()
    return out, not text[pos:].replace(",", " ").strip()


def check_number_list(text: str) -> bool:
    """True when ``text`` holds only numbers, whitespace and commas."""
    return not NUMBER_RE.sub(" ", text).replace(",", " ").strip()


# ----------------------------------------------------------------------------------------
def translate(tx: float, ty: float) -> np.ndarray:
    return np.array([[1.0, 0.0, tx], [0.0, 1.0, ty], [0.0, 0.0, 1.0]])


def scale(sx: float, sy: float) -> np.ndarray:
    return np.array([[sx, 0.0, 0.0], [0.0, sy, 0.0], [0.0, 0.0, 1.0]])


def parse_transform(text: str) -> np.ndarray:
    """A transform list (``"translate(10) rotate(30 5 5), scale(2)"``) → 3×3 matrix.
    Raises :class:`ValueSyntaxError` on anything else."""
    out = IDENTITY.copy()
    pos = 0
    text = text.strip()
    while pos < len(text):
        m = _TRANSFORM_RE.match(text, pos)
        if m is None:
            raise ValueSyntaxError(f"cannot read the transform '{text[pos:pos + 30]}'")
        name, args = m.group(1), m.group(2)
        if not check_number_list(args):
            raise ValueSyntaxError(f"{name}({args}) holds something that is not a number")
        v = parse_numbers(args)
        if len(v) not in _TRANSFORM_ARGS[name]:
            raise ValueSyntaxError(f"{name}() takes {' or '.join(map(str, _TRANSFORM_ARGS[name]))} "
                                   f"numbers, got {len(v)}")
        out = out @ _transform_matrix(name, v)
        pos = m.end()
    return out


def _transform_matrix(name: str, v: list[float]) -> np.ndarray:
    if name == "matrix":
        a, b, c, d, e, f = v
        return np.array([[a, c, e], [b, d, f], [0.0, 0.0, 1.0]])
    if name == "translate":
        return translate(v[0], v[1] if len(v) > 1 else 0.0)
    if name == "scale":
        return scale(v[0], v[1] if len(v) > 1 else v[0])
    if name == "rotate":
        a = math.radians(v[0])
        c, s = math.cos(a), math.sin(a)
        r = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        if len(v) == 3:   # rotate(a cx cy) = translate(cx cy) rotate(a) translate(-cx -cy)
            return translate(v[1], v[2]) @ r @ translate(-v[1], -v[2])
        return r
    if name == "skewX":
        return np.array([[1.0, math.tan(math.radians(v[0])), 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    return np.array([[1.0, 0.0, 0.0], [math.tan(math.radians(v[0])), 1.0, 0.0], [0.0, 0.0, 1.0]])


def parse_viewbox(text: str) -> tuple[float, float, float, float]:
    """``"min-x min-y width height"`` (whitespace and/or commas)."""
    if not check_number_list(text):
        raise ValueSyntaxError(f"viewBox '{text}' must be four numbers")
    v = parse_numbers(text)
    if len(v) != 4:
        raise ValueSyntaxError(f"viewBox '{text}' must be four numbers")
    return v[0], v[1], v[2], v[3]


def viewbox_matrix(viewbox: tuple[float, float, float, float], aspect: str | None,
                   viewport: tuple[float, float, float, float]) -> np.ndarray:
    """The viewBox → viewport map (SVG 1.1 §7.8), for every align value and meet/slice.

    viewport = (x, y, width, height) in the parent's user units."""
    vx, vy, vw, vh = viewbox
    px, py, pw, ph = viewport
    words = (aspect or "").split()
    if words and words[0] == "defer":
        words = words[1:]
    align = words[0].lower() if words else "xmidymid"
    if align not in _ALIGNS:
        raise ValueSyntaxError(f"preserveAspectRatio '{aspect}' has an unknown align value")
    if len(words) > 2 or (len(words) == 2 and words[1].lower() not in ("meet", "slice")):
        raise ValueSyntaxError(f"preserveAspectRatio '{aspect}' must be an align value and meet or slice")
    slice_ = len(words) > 1 and words[1].lower() == "slice"
    sx, sy = pw / vw, ph / vh
    if align != "none":
        sx = sy = max(sx, sy) if slice_ else min(sx, sy)
    tx, ty = px - vx * sx, py - vy * sy
    if align != "none":
        free_x, free_y = pw - vw * sx, ph - vh * sy
        tx += {"xmin": 0.0, "xmid": free_x / 2.0, "xmax": free_x}[align[:4]]
        ty += {"ymin": 0.0, "ymid": free_y / 2.0, "ymax": free_y}[align[4:]]
    return np.array([[sx, 0.0, tx], [0.0, sy, ty], [0.0, 0.0, 1.0]])


# ----------------------------------------------------------------------------------------
def parse_color(text: str) -> str | None:
    """A colour value → ``#rrggbb``; ``None`` for ``none``/``transparent``.

    Accepts #rgb, #rgba, #rrggbb, #rrggbbaa (alpha dropped), rgb()/rgba() with numbers or
    percentages, and the CSS named colours. Raises :class:`ValueSyntaxError` otherwise."""
    t = text.strip()
    low = t.lower()
    if low in ("none", "transparent"):
        return None
    if low in NAMED_COLORS:
        return NAMED_COLORS[low]
    m = _HEX_RE.fullmatch(t)
    if m:
        h = m.group(1).lower()
        if len(h) in (3, 4):
            return "#" + "".join(ch * 2 for ch in h[:3])
        if len(h) in (6, 8):
            return "#" + h[:6]
        raise ValueSyntaxError(f"'{text}' is not a hex colour")
    m = _RGB_RE.fullmatch(t)
    if m:
        parts = [p for p in re.split(r"[\s,/]+", m.group(1).strip()) if p]
        if len(parts) not in (3, 4):
            raise ValueSyntaxError(f"'{text}' is not an rgb() colour")
        rgb = []
        for p in parts[:3]:
            try:
                v = float(p[:-1]) * 255.0 / 100.0 if p.endswith("%") else float(p)
            except ValueError as exc:
                raise ValueSyntaxError(f"'{text}' is not an rgb() colour") from exc
            if not math.isfinite(v):
                raise ValueSyntaxError(f"'{text}' is not an rgb() colour")
            rgb.append(min(255, max(0, int(math.floor(v + 0.5)))))
        return "#%02x%02x%02x" % tuple(rgb)
    m = _HSL_RE.fullmatch(t)
    if m:
        return _hsl(text, [p for p in re.split(r"[\s,/]+", m.group(1).strip()) if p])
    raise ValueSyntaxError(f"'{text}' is not a colour")


def _hsl(text: str, parts: list[str]) -> str:
    """CSS hsl(hue, saturation %, lightness %) → #rrggbb (CSS Color 4 conversion)."""
    if len(parts) not in (3, 4) or not parts[1].endswith("%") or not parts[2].endswith("%"):
        raise ValueSyntaxError(f"'{text}' is not an hsl() colour")
    try:
        hue = float(parts[0].lower().removesuffix("deg"))
        sat = min(max(float(parts[1][:-1]) / 100.0, 0.0), 1.0)
        light = min(max(float(parts[2][:-1]) / 100.0, 0.0), 1.0)
    except ValueError as exc:
        raise ValueSyntaxError(f"'{text}' is not an hsl() colour") from exc
    if not all(math.isfinite(v) for v in (hue, sat, light)):
        raise ValueSyntaxError(f"'{text}' is not an hsl() colour")
    a = sat * min(light, 1.0 - light)

    def channel(n: int) -> int:
        k = (n + hue / 30.0) % 12.0
        value = light - a * max(-1.0, min(k - 3.0, 9.0 - k, 1.0))
        return int(math.floor(value * 255.0 + 0.5))

    return "#%02x%02x%02x" % (channel(0), channel(8), channel(4))


def parse_paint(text: str, current_color: str | None) -> str | None:
    """A fill/stroke paint → ``#rrggbb`` or ``None`` (no paint). ``url(#…)`` paint servers
    are drawn in their fallback colour, else black; ``currentColor`` is the ``color``
    property."""
    t = text.strip()
    if t.lower() == "currentcolor":
        return current_color
    m = _URL_RE.fullmatch(t)
    if m:
        fallback = m.group(1).strip()
        if fallback and fallback.lower() != "none":
            return parse_paint(fallback, current_color)
        return "#000000"
    return parse_color(t)


def parse_style(text: str) -> dict[str, str]:
    """``style="stroke: red; fill:none"`` → {'stroke': 'red', 'fill': 'none'}."""
    out = {}
    for decl in _CSS_COMMENT_RE.sub(" ", text).split(";"):
        name, sep, value = decl.partition(":")
        if sep:
            value = value.replace("!important", "").strip()
            if value:
                out[name.strip().lower()] = value
    return out


# ----------------------------------------------------------------------------------------
_SIMPLE_SELECTOR_RE = re.compile(r"(\*|[A-Za-z][\w-]*)?((?:[.#][\w-]+)*)")
_CSS_COMMENT_RE = re.compile(r"/\*.*?\*/", re.DOTALL)


class StyleSheet:
    """The simple-selector subset of CSS in ``<style>`` elements: ``tag``, ``.class``,
    ``#id``, ``*`` and their compounds (``path.outline``), comma-separated. Rules with
    combinators, pseudo-classes or attribute selectors, and @-rules, are not applied."""

    def __init__(self, text: str):
        self.rules: list[tuple[tuple[int, int, int], int, str | None, frozenset, frozenset, dict]] = []
        self.unsupported = 0
        for selectors, body in _css_rules(_CSS_COMMENT_RE.sub(" ", text)):
            decls = parse_style(body)
            if not decls:
                continue
            for sel in selectors.split(","):
                sel = sel.strip()
                m = _SIMPLE_SELECTOR_RE.fullmatch(sel)
                if not sel or m is None:
                    self.unsupported += 1
                    continue
                tag = m.group(1) if m.group(1) not in (None, "*") else None
                parts = re.findall(r"[.#][\w-]+", m.group(2))
                ids = frozenset(p[1:] for p in parts if p[0] == "#")
                classes = frozenset(p[1:] for p in parts if p[0] == ".")
                specificity = (len(ids), len(classes), int(tag is not None))
                self.rules.append((specificity, len(self.rules), tag, ids, classes, decls))
        self.rules.sort(key=lambda r: (r[0], r[1]))
        # each rule filed under one key it cannot match without (its id, else a class, else
        # its tag, else none): an element looks only at the rules filed under its own keys,
        # so matching is linear in the rules that could apply, not in all rules
        self._index: dict[tuple[str, str], list[int]] = {}
        for i, (_, _, rtag, ids, rclasses, _) in enumerate(self.rules):
            key = (("#", min(ids)) if ids else (".", min(rclasses)) if rclasses
                   else ("t", rtag) if rtag is not None else ("*", ""))
            self._index.setdefault(key, []).append(i)

    def __bool__(self) -> bool:
        return bool(self.rules)

    def declarations(self, tag: str, ident: str | None, class_attr: str | None) -> dict[str, str]:
        """The declarations that apply to an element, lowest to highest priority merged."""
        classes = set(class_attr.split()) if class_attr else set()
        keys = [("t", tag), ("*", "")] + [(".", c) for c in classes]
        if ident is not None:
            keys.append(("#", ident))
        candidates = sorted({i for key in keys for i in self._index.get(key, ())})
        out: dict[str, str] = {}
        for i in candidates:  # self.rules is in priority order, so are the candidates
            _, _, rtag, ids, rclasses, decls = self.rules[i]
            if rtag is not None and rtag != tag:
                continue
            if ids and (ident is None or ids != {ident}):
                continue
            if not rclasses <= classes:
                continue
            out.update(decls)
        return out


def _css_rules(text: str):
    """(selector text, declaration block) pairs at the top level; @-rules are skipped."""
    pos, n = 0, len(text)
    while pos < n:
        open_ = text.find("{", pos)
        if open_ < 0:
            return
        head = text[pos:open_].strip()
        if head.startswith("@") and ";" in head:   # @import ...; before the next block
            pos = text.find(";", pos) + 1
            continue
        depth, close = 1, open_ + 1
        while close < n and depth:
            depth += {"{": 1, "}": -1}.get(text[close], 0)
            close += 1
        if not head.startswith("@"):
            yield head, text[open_ + 1:close - 1]
        pos = close
