"""Which side of a meshed scan is the drawing side: the evidence, in the order it is trusted.

A meshed cloud is one consistently oriented sheet (:func:`ssk_cli.surface.cloud.mesh_cloud`);
what is left to decide is one sign for the whole sheet. The evidence, strongest first:

1. **Stations** — scanner positions recorded with the scan (E57 per-scan poses, ``--scanner``;
   ``method`` "station") or in its header (PCD ``VIEWPOINT``, PLY ``comment ssk_viewpoint``;
   "header"). A scanner sees the side of the surface it stands on, so each vertex votes, with
   its area, for the sign that turns its normal toward the station that saw it; the majority
   wins and ``agreement`` is the share of the voting area whose normal faces its station after
   the decision (1.0 for a clean single-sided scan; far less means stations or registration
   are wrong, and it warns).
2. **The robot's side**, ``--viewpoint`` ("viewpoint"): where no station is known it decides,
   area-weighted, as one station would; where stations decided, it only checks (a sheet turned
   clearly away from it, under :data:`~ssk_cli.tolerances.SIDE_REFUSE_SHARE` of the area facing
   it, is a scan of the wrong side and is refused by the caller).
3. **A guess from the shape** ("guess"): the convex side. The sheet is cut into about
   :data:`~ssk_cli.tolerances.SIDE_PATCHES` cubes; in each a quadric height field is fitted over
   the patch's PCA plane and its mean curvature says which side the patch bulges toward. A
   patch counts when its sagitta exceeds 3 x the fit's RMS residual (curvature, not noise) and
   it is not a saddle; the area-weighted majority of counting patches is the convex side, and
   ``guess_agreement`` is the share of their area that agrees. A column seen from outside, a
   bulging facade, a dome: normals outward. Where the shape does not tell (a flat or wavy
   wall: under :data:`~ssk_cli.tolerances.SIDE_CURVED_SHARE` of the area in counting patches,
   or their vote under :data:`~ssk_cli.tolerances.SIDE_GUESS_AGREEMENT`), the normals turn
   toward the file's origin when it lies off the surface (a sensor-frame cloud has its sensor
   there), else toward -y (ssk's test walls face the robot at -y), and it warns: the side is
   then a convention, not a measurement. The origin of site coordinates is never taken for a
   scanner when the shape tells.

A wall drawn on its concave side (an apse, a scanner inside a curved wall) is right only with a
station or ``--viewpoint``: the shape alone calls it a column.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from .. import tolerances
from ..errors import SskWarning
from ..geometry import face_areas


@dataclass
class SideReport:
    """How the drawing side was decided (for the summary and the Surface's ``side`` attributes).

    method : "station", "header", "viewpoint", "guess" or "winding" (meshes: their faces).
    agreement : share (0..1) of the area whose normals agree with the evidence that decided.
    guess : what the shape alone says: "convex" (the normals are on the convex side), "concave",
    or "flat" (no cue). guess_agreement : share (0..1) of the curved patches' area agreeing with
    the final normals (None where the shape gives no cue). detail : a phrase for the summary.
    """

    method: str = "guess"
    agreement: float = 1.0
    guess: str = "flat"
    guess_agreement: float | None = None
    detail: str = ""

    def summary(self) -> str:
        text = f"side: {self.method}"
        if self.detail:
            text += f" ({self.detail})"
        if self.method != "guess" and self.guess_agreement is not None:
            text += f"; the convex-side guess agrees on {100 * self.guess_agreement:.0f} % of the curved area"
        return text


def vertex_areas(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(V,) a third of the area of the faces (F, 3) around each vertex, m²."""
    area = face_areas(vertices, faces)
    return np.bincount(faces.ravel(), weights=np.repeat(area / 3.0, 3), minlength=len(vertices))


def assign_stations(vertices: np.ndarray, normals: np.ndarray, stations: np.ndarray) -> np.ndarray:
    """(V,) the index of the station (S, 3) that saw each vertex (V, 3) with normal (V, 3)
    (either sign): the nearest that sees it less obliquely than
    :data:`~ssk_cli.tolerances.SIDE_GRAZING_COSINE`, else the nearest. Occlusion is not
    traced: a station behind another part of the wall may be chosen for points it could not see."""
    stations = np.asarray(stations, dtype=float)
    if len(stations) == 1:
        return np.zeros(len(vertices), dtype=np.int64)
    best = np.zeros(len(vertices), dtype=np.int64)
    best_key = np.full(len(vertices), np.inf)
    for k, station in enumerate(stations):
        to = station - vertices
        dist = np.linalg.norm(to, axis=1)
        cosine = np.abs(np.einsum("ij,ij->i", to, normals)) / np.maximum(dist, 1e-300)
        key = dist + np.where(cosine >= tolerances.SIDE_GRAZING_COSINE, 0.0, 1e12)
        better = key < best_key
        best[better], best_key[better] = k, key[better]
    return best


def labels_of_vertices(vertices: np.ndarray, points: np.ndarray, labels: np.ndarray, *, seed: int = 0,
                       sample: int = 400_000) -> np.ndarray:
    """(V,) the label (station index, -1 = none) of the nearest of up to ``sample`` of the
    labelled ``points`` (N, 3) (``labels`` (N,)) to each vertex (V, 3): the meshed vertices are
    denoised and thinned points, so their station is that of the scan points around them."""
    from scipy.spatial import cKDTree

    if len(points) > sample:
        pick = np.random.default_rng(seed).choice(len(points), sample, replace=False)
        points, labels = points[pick], labels[pick]
    _, nearest = cKDTree(points).query(vertices, k=1, workers=-1)
    return np.asarray(labels)[nearest]


def convexity(vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray, *, sample: int = 200_000,
              seed: int = 0):
    """What the shape says about the side of the oriented sheet (V, 3), (F, 3), normals (V, 3).

    Returns (vote, curved_share): ``vote`` the share (0..1) of the curved patches' area whose
    normals point to their convex side (None when no patch is curved), ``curved_share`` the
    share of the whole area in curved patches. Patches: cubes of side (bounding-box diagonal /
    ``SIDE_PATCHES``) holding at least 20 vertices; fit h = a u² + b uv + c v² + d u + e v + f
    over the patch's PCA plane, h along its normal turned like the sheet's; mean curvature
    a + c < 0 means the patch bulges toward the normals (convex on their side). Over
    ``sample`` vertices, a random subset of them (with their areas) is fitted."""
    area = vertex_areas(vertices, faces)
    if len(vertices) > sample:
        pick = np.sort(np.random.default_rng(seed).choice(len(vertices), sample, replace=False))
        vertices, normals, area = vertices[pick], normals[pick], area[pick]
    lo = vertices.min(axis=0)
    diagonal = float(np.linalg.norm(vertices.max(axis=0) - lo))
    if not diagonal > 0:
        return None, 0.0
    cell = diagonal / tolerances.SIDE_PATCHES
    key = np.floor((vertices - lo) / cell).astype(np.int64)
    _, label = np.unique(key, axis=0, return_inverse=True)
    label = label.ravel()
    order = np.argsort(label, kind="stable")
    bounds = np.flatnonzero(np.diff(label[order])) + 1
    convex_area = curved_area = 0.0
    for members in np.split(order, bounds):
        if len(members) < 20:
            continue
        p = vertices[members]
        centre = p.mean(axis=0)
        _, vecs = np.linalg.eigh(np.cov((p - centre).T))
        e1, e2, n = vecs[:, 2], vecs[:, 1], vecs[:, 0]
        if normals[members].sum(axis=0) @ n < 0:
            n = -n
        local = p - centre
        u, v, h = local @ e1, local @ e2, local @ n
        design = np.column_stack([u * u, u * v, v * v, u, v, np.ones_like(u)])
        coef, *_ = np.linalg.lstsq(design, h, rcond=None)
        a, b, c = coef[:3]
        curvatures = np.linalg.eigvalsh(np.array([[a, b / 2], [b / 2, c]]))
        if curvatures[0] * curvatures[1] < 0 and np.min(np.abs(curvatures)) > 0.5 * np.max(np.abs(curvatures)):
            continue                                   # a saddle: no convex side
        residual = float(np.sqrt(np.mean((design @ coef - h) ** 2)))
        sagitta = abs(a + c) * float(np.mean(u * u + v * v))
        if not sagitta > 3.0 * residual:
            continue
        weight = float(area[members].sum())
        curved_area += weight
        if a + c < 0:
            convex_area += weight
    total = float(area.sum())
    if curved_area <= 0:
        return None, 0.0
    return convex_area / curved_area, curved_area / max(total, 1e-300)


def facing_share(vertices: np.ndarray, normals: np.ndarray, weights: np.ndarray, targets: np.ndarray) -> float:
    """Share (0..1) of ``weights`` (V,) at vertices (V, 3) whose normals (V, 3) point toward
    their ``targets`` (V, 3) or (3,)."""
    toward = np.einsum("ij,ij->i", normals, np.broadcast_to(targets, vertices.shape) - vertices) > 0
    return float(weights[toward].sum() / max(weights.sum(), 1e-300))


def fallback_point(vertices: np.ndarray, normals: np.ndarray | None = None,
                   weights: np.ndarray | None = None) -> tuple[tuple[float, float, float], str]:
    """The point a sheet (V, 3) without stations, viewpoint or shape cue turns toward: the
    origin when no vertex lies within 1 % of the bounding-box diagonal of it and (given the
    sheet's normals (V, 3) and vertex weights (V,)) at least 90 % of the sheet faces one way
    from it, else a point 10 diagonals toward -y of the centre; and a phrase naming it."""
    diagonal = float(np.linalg.norm(np.ptp(vertices, axis=0)))
    if np.min(np.linalg.norm(vertices, axis=1)) > 0.01 * diagonal:
        share = 1.0 if normals is None else facing_share(vertices, normals, weights, np.zeros(3))
        if max(share, 1.0 - share) >= 0.9:
            return (0.0, 0.0, 0.0), "toward the file's origin 0,0,0"
    centre = vertices.mean(axis=0)
    return (float(centre[0]), float(centre[1] - 10.0 * diagonal), float(centre[2])), "toward -y"


def decide_side(vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray, *, stations=None,
                station_of=None, recorded: str = "station", viewpoint=None) -> tuple[bool, SideReport]:
    """Whether to flip the consistently oriented sheet (V, 3), (F, 3), unit normals (V, 3), and
    the :class:`SideReport` (see the module's docstring for the order of evidence).

    stations : (S, 3) metres or None; station_of : (V,) int index of each vertex's station (-1:
    none known) or None (then :func:`assign_stations`). recorded : the ``method`` stations
    decide by ("station" or "header"). viewpoint : (3,) metres or None. Warns (SskWarning)
    when stations disagree among themselves and when the side is only a convention."""
    weights = vertex_areas(vertices, faces)
    vote, curved = convexity(vertices, faces, normals)
    has_cue = vote is not None and curved >= tolerances.SIDE_CURVED_SHARE and \
        max(vote, 1.0 - vote) >= tolerances.SIDE_GUESS_AGREEMENT
    stations = None if stations is None or len(stations) == 0 else np.asarray(stations, dtype=float)
    report = SideReport()
    if stations is not None:
        owner = assign_stations(vertices, normals, stations) if station_of is None else np.asarray(station_of)
        known = owner >= 0
        if known.any():
            targets = stations[np.clip(owner, 0, None)]
            share = facing_share(vertices[known], normals[known], weights[known], targets[known])
            flip = share < 0.5
            report.method, report.agreement = recorded, max(share, 1.0 - share)
            n_used = len(np.unique(owner[known]))
            report.detail = (f"{n_used} station{'s' if n_used != 1 else ''}; "
                             f"{100 * report.agreement:.1f} % of the area faces the station that saw it")
            if report.agreement < tolerances.SIDE_STATION_AGREEMENT:
                warnings.warn(f"only {100 * report.agreement:.0f} % of the scan's area faces the station that saw "
                              f"it: the stations or the registration are off; give `viewpoint` X,Y,Z (the robot's "
                              f"side) to decide", SskWarning, stacklevel=3)
            return flip, _with_guess(report, vote, has_cue, flip)
    if viewpoint is not None:
        share = facing_share(vertices, normals, weights, np.asarray(viewpoint, dtype=float))
        flip = share < 0.5
        report.method, report.agreement = "viewpoint", max(share, 1.0 - share)
        report.detail = f"{100 * report.agreement:.0f} % of the area faces it"
        return flip, _with_guess(report, vote, has_cue, flip)
    if has_cue:
        flip = vote < 0.5
        report.method, report.guess = "guess", "convex"
        report.agreement = report.guess_agreement = max(vote, 1.0 - vote)
        report.detail = (f"normals on the convex side; {100 * report.agreement:.0f} % of the curved area agrees "
                         f"(a concave wall needs `viewpoint` or a station)")
        return flip, report
    point, where = fallback_point(vertices, normals, weights)
    share = facing_share(vertices, normals, weights, np.asarray(point))
    flip = share < 0.5
    report.method, report.agreement, report.guess = "guess", max(share, 1.0 - share), "flat"
    report.detail = f"no station and no curvature to tell: {where}"
    warnings.warn(f"the scan records no scanner position and its shape does not tell the side (flat, or curved "
                  f"both ways): the normals were turned {where}, a convention; give `viewpoint` X,Y,Z (the robot's "
                  f"side) or `scanner` X,Y,Z", SskWarning, stacklevel=3)
    return flip, report


def _with_guess(report: SideReport, vote, has_cue: bool, flip: bool) -> SideReport:
    """``report`` with what the shape alone says about the decided side."""
    if has_cue:
        convex_share = (1.0 - vote) if flip else vote       # after the flip
        report.guess = "convex" if convex_share >= 0.5 else "concave"
        report.guess_agreement = convex_share
    return report
