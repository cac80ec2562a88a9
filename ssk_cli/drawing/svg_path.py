"""SVG path data and basic shapes as cubic Bézier subpaths (SVG 1.1 §8.3, §9, App. F.6).

Geometry is built in the element's local user units by a :class:`PathBuilder`: lines and
quadratics become cubics at once (lines with control points at 1/3 and 2/3, quadratics
elevated exactly); elliptical arcs are kept in endpoint form until the transform to paper
space is known, so that :func:`arcs_to_cubics` can choose the number of cubics that keeps
the deviation within a tolerance in metres.
"""

from __future__ import annotations

import re

import numpy as np

from ..errors import InputError

NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
NUMBER_RE = re.compile(NUMBER)


def _whole_number(name: str) -> str:
    """A number read by maximal munch, never split by backtracking (an atomic group
    written as lookahead + backreference, which Python < 3.11 also accepts)."""
    return rf"(?=(?P<{name}>{NUMBER}))(?P={name})"


_ARGS_RE = re.compile(rf"(?:[\s,]*{_whole_number('n')})*[\s,]*")
_COMMAND_RE = re.compile(r"([MmZzLlHhVvCcSsQqTtAa])([^MmZzLlHhVvCcSsQqTtAa]*)")
_SEP = r"[\s,]*"
# one elliptical-arc argument tuple: flags are single characters and need no separator
_ARC_RE = re.compile(
    rf"{_SEP}{_whole_number('rx')}{_SEP}{_whole_number('ry')}{_SEP}{_whole_number('phi')}"
    rf"{_SEP}(?P<large>[01]){_SEP}(?P<sweep>[01]){_SEP}{_whole_number('x')}{_SEP}{_whole_number('y')}")
_ARITY = {"m": 2, "l": 2, "t": 2, "h": 1, "v": 1, "c": 6, "s": 4, "q": 4, "z": 0}
_CLOSE_EPS = 1e-9
_MAX_ARC_CUBICS = 4096


class Subpath:
    """One pen-down run in local user units.

    ``flat`` holds the cubic segments' control points, 8 floats each (x0 y0 x1 y1 x2 y2 x3 y3);
    ``arcs`` holds ``(position, (x0, y0, rx, ry, phi_deg, large, sweep, x, y))``: the arc
    comes before cubic number ``position`` of ``flat``.
    """

    __slots__ = ("flat", "arcs", "closed", "start", "end")

    def __init__(self):
        self.flat: list[float] = []
        self.arcs: list[tuple[int, tuple]] = []
        self.closed = False
        self.start = self.end = (0.0, 0.0)

    @property
    def n_primitives(self) -> int:
        return len(self.flat) // 8 + len(self.arcs)


class PathBuilder:
    """Pen commands in absolute local coordinates → list of :class:`Subpath`."""

    def __init__(self):
        self.subpaths: list[Subpath] = []
        self.current: Subpath | None = None
        self.x = self.y = 0.0          # current point
        self.start_x = self.start_y = 0.0
        self.last_was_arc = False

    def move(self, x: float, y: float) -> None:
        self._finish()
        self.current = Subpath()
        self.x, self.y = x, y
        self.start_x, self.start_y = x, y

    def _open(self) -> Subpath:
        if self.current is None:       # drawing after Z without M starts at the subpath start
            self.move(self.x, self.y)
        return self.current

    def line(self, x: float, y: float) -> None:
        sp = self._open()
        x0, y0 = self.x, self.y
        dx, dy = (x - x0) / 3.0, (y - y0) / 3.0
        sp.flat.extend((x0, y0, x0 + dx, y0 + dy, x - dx, y - dy, x, y))
        self.x, self.y = x, y
        self.last_was_arc = False

    def cubic(self, x1: float, y1: float, x2: float, y2: float, x: float, y: float) -> None:
        sp = self._open()
        sp.flat.extend((self.x, self.y, x1, y1, x2, y2, x, y))
        self.x, self.y = x, y
        self.last_was_arc = False

    def quadratic(self, x1: float, y1: float, x: float, y: float) -> None:
        """Exact degree elevation: C1 = Q0 + 2/3 (Q1 - Q0), C2 = Q2 + 2/3 (Q1 - Q2)."""
        x0, y0 = self.x, self.y
        self.cubic(x0 + 2.0 / 3.0 * (x1 - x0), y0 + 2.0 / 3.0 * (y1 - y0),
                   x + 2.0 / 3.0 * (x1 - x), y + 2.0 / 3.0 * (y1 - y), x, y)

    def arc(self, rx: float, ry: float, phi_deg: float, large: bool, sweep: bool,
            x: float, y: float) -> None:
        """Elliptical arc in endpoint form (F.6.2): skipped when the endpoints coincide,
        a line when a radius is zero (F.6.2)."""
        if x == self.x and y == self.y:
            return
        rx, ry = abs(rx), abs(ry)
        if rx == 0.0 or ry == 0.0:
            self.line(x, y)
            return
        sp = self._open()
        sp.arcs.append((len(sp.flat) // 8, (self.x, self.y, rx, ry, phi_deg, bool(large), bool(sweep), x, y)))
        self.x, self.y = x, y
        self.last_was_arc = True

    def close(self) -> None:
        """Z: a line back to the subpath start unless already there (a nearly-equal end,
        from summed relative coordinates, is snapped onto the start)."""
        sp = self.current
        if sp is None:
            return
        sx, sy = self.start_x, self.start_y
        if self.x != sx or self.y != sy:
            scale = max(1.0, abs(sx), abs(sy))
            if sp.n_primitives and abs(self.x - sx) <= _CLOSE_EPS * scale and abs(self.y - sy) <= _CLOSE_EPS * scale:
                if self.last_was_arc:
                    pos, p = sp.arcs[-1]
                    if p[:2] != (sx, sy):       # never make an arc's endpoints equal
                        sp.arcs[-1] = (pos, p[:7] + (sx, sy))
                else:
                    sp.flat[-2], sp.flat[-1] = sx, sy
            else:
                self.line(sx, sy)
        sp.closed = True
        self.x, self.y = sx, sy
        self._finish()

    def _finish(self) -> None:
        sp = self.current
        if sp is not None and sp.n_primitives:
            sp.start, sp.end = (self.start_x, self.start_y), (self.x, self.y)
            self.subpaths.append(sp)
        self.current = None

    def result(self) -> list[Subpath]:
        self._finish()
        return self.subpaths


# ----------------------------------------------------------------------------------------
# path data
def parse_path_data(d: str) -> tuple[list[Subpath], str | None]:
    """Parse a ``d`` attribute. Returns the subpaths and ``None``, or the subpaths up to the
    first error and a description of that error (SVG F.2: render up to the error)."""
    b = PathBuilder()
    first = _COMMAND_RE.search(d)
    if first is None:
        return [], (None if not d.strip() else "no path command found")
    if d[:first.start()].strip():
        return [], f"unexpected '{d[:first.start()].strip()[:20]}' before the first command"
    if first.group(1) not in "Mm":
        return [], "path data must begin with a moveto (M or m)"
    # reflection state for S/T: the previous cubic's 2nd and quadratic's control point
    prev_cubic: tuple[float, float] | None = None
    prev_quad: tuple[float, float] | None = None
    for match in _COMMAND_RE.finditer(d):
        cmd, args = match.group(1), match.group(2)
        low = cmd.lower()
        rel = cmd != cmd.upper()
        if low == "a":
            error = _parse_arcs(b, args, rel)
            prev_cubic = prev_quad = None
            if error:
                return b.result(), error
            continue
        if low == "z":
            if args.strip(" \t\r\n,"):
                return b.result(), f"numbers after '{cmd}': '{args.strip()[:20]}'"
            b.close()
            prev_cubic = prev_quad = None
            continue
        error = None
        readable = _ARGS_RE.match(args).end()
        if readable != len(args):       # keep the complete groups before the bad text
            error = f"cannot read '{args[readable:readable + 20].strip()}' after '{cmd}'"
            args = args[:readable]
        nums = [float(t) for t in NUMBER_RE.findall(args)]
        arity = _ARITY[low]
        usable = len(nums) - len(nums) % arity
        if not nums:
            return b.result(), error or f"'{cmd}' without coordinates"
        if usable != len(nums) and error is None:
            error = f"'{cmd}' needs its numbers in groups of {arity}, got {len(nums)}"
        prev_cubic, prev_quad = _draw(b, low, rel, nums[:usable], prev_cubic, prev_quad)
        if error:
            return b.result(), error
    return b.result(), None


def _draw(b: PathBuilder, low: str, rel: bool, nums: list[float], prev_cubic, prev_quad):
    """Draw one command's complete groups of numbers (``low`` its lower-case letter, ``rel``
    relative) from the builder's current point; returns the reflection state for S/T after it:
    (the last cubic's 2nd control point, the last quadratic's control point), None where the
    command breaks the chain."""
    if low in "mlhv":
        _lines(b, low, rel, nums)
        return None, None
    if low in "cs":
        return _cubics(b, low == "s", rel, nums, prev_cubic), None
    return None, _quadratics(b, low == "t", rel, nums, prev_quad)


def _lines(b: PathBuilder, low: str, rel: bool, nums: list[float]) -> None:
    """M (a moveto, then implicit linetos), L, H and V."""
    x, y = b.x, b.y
    if low in "hv":
        for p in nums:
            if low == "h":
                x = p + x if rel else p
            else:
                y = p + y if rel else p
            b.line(x, y)
        return
    for i in range(0, len(nums), 2):
        px, py = nums[i], nums[i + 1]
        if rel:
            px, py = px + x, py + y
        if low == "m" and i == 0:
            b.move(px, py)
        else:                   # implicit lineto after a moveto
            b.line(px, py)
        x, y = px, py


def _cubics(b: PathBuilder, smooth: bool, rel: bool, nums: list[float], prev):
    """C, or S (``smooth``: the first control point the reflection of ``prev``, the previous
    cubic's second one, about the current point). Returns the last second control point."""
    x, y = b.x, b.y
    for i in range(0, len(nums), 4 if smooth else 6):
        if smooth:
            x2, y2, px, py = nums[i:i + 4]
            if rel:
                x2, y2, px, py = x2 + x, y2 + y, px + x, py + y
            x1, y1 = (2 * x - prev[0], 2 * y - prev[1]) if prev else (x, y)
        else:
            x1, y1, x2, y2, px, py = nums[i:i + 6]
            if rel:
                x1, y1, x2, y2, px, py = x1 + x, y1 + y, x2 + x, y2 + y, px + x, py + y
        b.cubic(x1, y1, x2, y2, px, py)
        prev, x, y = (x2, y2), px, py
    return prev


def _quadratics(b: PathBuilder, smooth: bool, rel: bool, nums: list[float], prev):
    """Q, or T (``smooth``: the control point the reflection of ``prev`` about the current
    point). Returns the last control point."""
    x, y = b.x, b.y
    for i in range(0, len(nums), 2 if smooth else 4):
        if smooth:
            px, py = nums[i], nums[i + 1]
            if rel:
                px, py = px + x, py + y
            x1, y1 = (2 * x - prev[0], 2 * y - prev[1]) if prev else (x, y)
        else:
            x1, y1, px, py = nums[i:i + 4]
            if rel:
                x1, y1, px, py = x1 + x, y1 + y, px + x, py + y
        b.quadratic(x1, y1, px, py)
        prev, x, y = (x1, y1), px, py
    return prev


def _parse_arcs(b: PathBuilder, args: str, rel: bool) -> str | None:
    pos, n = 0, 0
    while True:
        m = _ARC_RE.match(args, pos)
        if m is None:
            break
        rx, ry, phi, large, sweep, px, py = m.group("rx", "ry", "phi", "large", "sweep", "x", "y")
        px, py = float(px), float(py)
        if rel:
            px, py = px + b.x, py + b.y
        b.arc(float(rx), float(ry), float(phi), large == "1", sweep == "1", px, py)
        pos, n = m.end(), n + 1
    rest = args[pos:].strip(" \t\r\n,")
    if rest:
        return f"cannot read arc arguments '{rest[:20]}'"
    if n == 0:
        return "'A' without arguments"
    return None


# ----------------------------------------------------------------------------------------
# basic shapes (SVG 1.1 §9: each is the equivalent path)
def rect_subpaths(x: float, y: float, w: float, h: float, rx: float, ry: float) -> list[Subpath]:
    """Rect outline; ``rx``/``ry`` already resolved and clamped to w/2, h/2."""
    b = PathBuilder()
    b.move(x + rx, y)
    b.line(x + w - rx, y)
    if rx > 0 and ry > 0:
        b.arc(rx, ry, 0, False, True, x + w, y + ry)
        b.line(x + w, y + h - ry)
        b.arc(rx, ry, 0, False, True, x + w - rx, y + h)
        b.line(x + rx, y + h)
        b.arc(rx, ry, 0, False, True, x, y + h - ry)
        b.line(x, y + ry)
        b.arc(rx, ry, 0, False, True, x + rx, y)
    else:
        b.line(x + w, y + h)
        b.line(x, y + h)
    b.close()
    return b.result()


def ellipse_subpaths(cx: float, cy: float, rx: float, ry: float) -> list[Subpath]:
    """Ellipse outline from (cx + rx, cy) in the positive-angle direction, as 4 quarter arcs."""
    b = PathBuilder()
    b.move(cx + rx, cy)
    b.arc(rx, ry, 0, False, True, cx, cy + ry)
    b.arc(rx, ry, 0, False, True, cx - rx, cy)
    b.arc(rx, ry, 0, False, True, cx, cy - ry)
    b.arc(rx, ry, 0, False, True, cx + rx, cy)
    b.close()
    return b.result()


def polyline_subpaths(points: np.ndarray, closed: bool) -> list[Subpath]:
    """``points`` : (n, 2) float, user units → one subpath of n-1 (+1 closing) lines."""
    if len(points) < 2:
        return []
    if closed and np.any(points[-1] != points[0]):
        points = np.vstack([points, points[:1]])
    p0, p1 = points[:-1], points[1:]
    d = (p1 - p0) / 3.0
    cubics = np.stack([p0, p0 + d, p1 - d, p1], axis=1)
    sp = Subpath()
    sp.flat = cubics.ravel().tolist()
    sp.closed = closed
    sp.start, sp.end = tuple(points[0].tolist()), tuple(points[-1].tolist())
    return [sp]


# ----------------------------------------------------------------------------------------
# arcs → cubics, vectorised over all the arcs of a drawing
def arc_centers(params: np.ndarray) -> tuple[np.ndarray, ...]:
    """Endpoint → centre parameterisation (SVG F.6.5), radii scaled up when too small
    (F.6.6). ``params`` : (A, 9) rows (x0, y0, rx, ry, phi_deg, large, sweep, x, y) with
    distinct endpoints and non-zero radii. Returns cx, cy, rx, ry, phi, theta1, dtheta,
    each (A,), angles in radians."""
    x0, y0, rx, ry, phi_deg, large, sweep, x, y = params.T
    rx, ry = np.abs(rx), np.abs(ry)
    phi = np.radians(np.mod(phi_deg, 360.0))
    c, s = np.cos(phi), np.sin(phi)
    hx, hy = (x0 - x) / 2.0, (y0 - y) / 2.0
    x1p, y1p = c * hx + s * hy, -s * hx + c * hy                     # (F.6.5.1)
    with np.errstate(over="ignore"):
        lam = (x1p / rx) ** 2 + (y1p / ry) ** 2                      # (F.6.6.2)
    scaled = lam >= 1.0            # radii scaled up: the centre is the chord midpoint
    # rx·√λ and ry·√λ (F.6.6.3) written so that tiny radii (1e-300) do not overflow
    rx, ry = (np.where(scaled, np.hypot(x1p, y1p * (rx / ry)), rx),
              np.where(scaled, np.hypot(x1p * (ry / rx), y1p), ry))
    # (F.6.5.2)'s radicand divided through by rx²ry²: (1 - λ) / λ, no overflow for huge radii
    ratio = np.divide(1.0 - lam, lam, out=np.zeros_like(lam), where=lam > 0)
    coef = np.where(scaled, 0.0, np.sqrt(np.maximum(ratio, 0.0)))
    coef = np.where(large == sweep, -coef, coef)
    cxp, cyp = coef * y1p * (rx / ry), -coef * x1p * (ry / rx)       # (F.6.5.2)
    cx = c * cxp - s * cyp + (x0 + x) / 2.0                          # (F.6.5.3)
    cy = s * cxp + c * cyp + (y0 + y) / 2.0
    theta1 = np.arctan2((y1p - cyp) / ry, (x1p - cxp) / rx)          # (F.6.5.5)
    dtheta = np.arctan2((-y1p - cyp) / ry, (-x1p - cxp) / rx) - theta1   # (F.6.5.6)
    sweep = sweep.astype(bool)
    dtheta = np.where(sweep & (dtheta < 0), dtheta + 2.0 * np.pi, dtheta)
    dtheta = np.where(~sweep & (dtheta > 0), dtheta - 2.0 * np.pi, dtheta)
    return cx, cy, rx, ry, phi, theta1, dtheta


def unit_arc_error(theta):
    """Largest radial error of the standard cubic (k = 4/3 tan(θ/4)) for a unit-circle arc
    of angle θ: 2 sin⁶(θ/4) / (27 cos²(θ/4))."""
    q = np.asarray(theta) / 4.0
    return 2.0 * np.sin(q) ** 6 / (27.0 * np.cos(q) ** 2)


def arc_segment_counts(dtheta: np.ndarray, scale: np.ndarray, tolerance: float) -> np.ndarray:
    """Cubics per arc so that ``scale`` × unit error ≤ ``tolerance``, at least one per 90°.
    dtheta, scale : (A,) radians and metres (σ_max of the arc's unit-circle map)."""
    sweep = np.abs(np.asarray(dtheta, dtype=float))
    scale = np.asarray(scale, dtype=float)
    n = np.maximum(1, np.ceil(sweep / (np.pi / 2.0) - 1e-9))
    with np.errstate(divide="ignore"):
        # small-angle inverse of unit_arc_error, then checked with the exact expression
        theta_max = 4.0 * (13.5 * tolerance / scale) ** (1.0 / 6.0)
    n = np.maximum(n, np.ceil(sweep / theta_max - 1e-9))
    n = np.minimum(n, _MAX_ARC_CUBICS)
    for _ in range(8):
        short = (scale * unit_arc_error(sweep / n) > tolerance) & (n < _MAX_ARC_CUBICS)
        if not short.any():
            break
        n = n + short
    return n.astype(np.int64)


def apply_affine(linear: np.ndarray, offset: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Per-row affine maps: linear (K, 2, 2), offset (K, 2), points (K, P, 2) → (K, P, 2)."""
    x, y = points[..., 0], points[..., 1]
    return np.stack([linear[:, 0, 0, None] * x + linear[:, 0, 1, None] * y + offset[:, 0, None],
                     linear[:, 1, 0, None] * x + linear[:, 1, 1, None] * y + offset[:, 1, None]], axis=-1)


def largest_singular_values(m: np.ndarray) -> np.ndarray:
    """σ_max of each (…, 2, 2) matrix, closed form."""
    a, b, c, d = m[..., 0, 0], m[..., 0, 1], m[..., 1, 0], m[..., 1, 1]
    frob = a * a + b * b + c * c + d * d
    det = a * d - b * c
    return np.sqrt((frob + np.sqrt(np.maximum(frob * frob - 4.0 * det * det, 0.0))) / 2.0)


def arcs_to_cubics(params: np.ndarray, linear: np.ndarray, tolerance: float) -> tuple[np.ndarray, np.ndarray]:
    """Arcs → cubics in local units: (M, 4, 2) control points and (A,) cubics per arc.

    params : (A, 9) endpoint form; linear : (A, 2, 2) each arc's map to paper metres. Arc i
    is the image of a unit-circle arc under S_i = R(φ)·diag(rx, ry); its cubics deviate from
    it by at most σ_max(linear_i·S_i) × the unit-circle error, kept ≤ ``tolerance``."""
    with np.errstate(over="ignore", invalid="ignore"):
        cx, cy, rx, ry, phi, theta1, dtheta = arc_centers(params)
        c, s = np.cos(phi), np.sin(phi)
        shape = np.stack([np.stack([c * rx, -s * ry], -1), np.stack([s * rx, c * ry], -1)], -2)   # (A, 2, 2)
        scale = largest_singular_values(linear @ shape)
        counts = arc_segment_counts(dtheta, scale, tolerance)
    # radii a billion times the half chord: the arc is its chord (sagitta < 1e-9 chord)
    straight = (np.minimum(rx, ry) > 1e9 * np.hypot(params[:, 7] - params[:, 0], params[:, 8] - params[:, 1])) | ~np.isfinite(dtheta)
    if np.any(straight & (params[:, 5] != 0)):
        raise InputError("an arc whose radius is a billion times its chord goes the long way round: it would be "
                         "far larger than any wall; fix its rx/ry")
    if not np.all(np.isfinite(params)) or np.any(~straight & ~np.isfinite(scale)):
        raise InputError("a circle, ellipse or arc is too large to draw in double precision (a radius near "
                         "1e308?); fix its r or rx/ry")
    counts[straight] = 1
    same_ends = (params[:, 0] == params[:, 7]) & (params[:, 1] == params[:, 8])
    counts[same_ends] = 0                            # an arc to its own start is omitted (F.6.2)
    arc = np.repeat(np.arange(len(params)), counts)
    first = np.cumsum(counts) - counts
    step = np.arange(len(arc)) - first[arc]
    delta = dtheta[arc] / counts[arc]
    a0 = theta1[arc] + delta * step
    a1 = a0 + delta
    k = (4.0 / 3.0 * np.tan(delta / 4.0))[:, None]
    p0 = np.stack([np.cos(a0), np.sin(a0)], -1)
    p3 = np.stack([np.cos(a1), np.sin(a1)], -1)
    t0 = np.stack([-p0[:, 1], p0[:, 0]], -1)
    t3 = np.stack([-p3[:, 1], p3[:, 0]], -1)
    unit = np.stack([p0, p0 + k * t0, p3 - k * t3, p3], axis=1)       # (M, 4, 2)
    with np.errstate(over="ignore", invalid="ignore"):
        out = apply_affine(shape[arc], np.stack([cx, cy], -1)[arc], unit)
    line = straight & (counts > 0)
    ends = np.stack([params[line, 0:2], params[line, 7:9]], 1)            # (l, 2, 2)
    out[first[line]] = ends[:, :1] + (ends[:, 1:] - ends[:, :1]) * np.array([0, 1, 2, 3])[None, :, None] / 3.0
    if not np.all(np.isfinite(out)):
        raise InputError("an arc's radius is too large to draw in double precision (e.g. 1e308); fix its rx/ry or r")
    drawn = counts > 0                               # exact endpoints keep C0 continuity
    out[first[drawn], 0] = params[drawn, 0:2]
    out[(first + counts - 1)[drawn], 3] = params[drawn, 7:9]
    return out, counts
