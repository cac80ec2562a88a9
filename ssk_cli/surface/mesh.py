"""Triangle-mesh topology and repair, in plain numpy/scipy (no per-face Python loops).

A mesh is ``vertices : (V, 3) float`` and ``faces : (F, 3) int``. Edges are keyed by their
sorted vertex pair; a *half-edge* keeps the direction in which a face walks it.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from ..errors import GeometryError, SskWarning
from ..geometry import face_areas, face_cross, vertex_normals  # noqa: F401  (re-exported: M.face_areas)
from .. import tolerances as T


def half_edges(faces: np.ndarray) -> np.ndarray:
    """Directed edges of every face, (3F, 2) int: rows f, F+f, 2F+f are face f's edges."""
    return np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])


def edge_keys(edges: np.ndarray, n) -> np.ndarray:
    """One int64 key (E,) per undirected edge ``edges`` (E, 2) of vertex ids below ``n``:
    min · n + max, the same for both directions."""
    n = np.int64(n)
    return np.minimum(edges[:, 0], edges[:, 1]) * n + np.maximum(edges[:, 0], edges[:, 1])


@dataclass
class EdgeTable:
    """Unique undirected edges and how faces use them."""

    edges: np.ndarray        # (E, 2) int, sorted vertex pairs
    counts: np.ndarray       # (E,) int, faces using each edge
    half_to_edge: np.ndarray  # (3F,) int, edge of each half-edge
    halves: np.ndarray       # (3F, 2) int, the directed half-edges
    by_edge: np.ndarray | None = None  # (3F,) int, the half-edges ordered by edge (stable), if known

    @property
    def boundary(self) -> np.ndarray:
        """(B, 2) directed boundary half-edges, as the faces walk them."""
        mask = self.counts[self.half_to_edge] == 1
        return self.halves[mask]


def edge_table(faces: np.ndarray) -> EdgeTable:
    """The :class:`EdgeTable` of ``faces`` (F, 3): what ``np.unique(keys, return_inverse=True,
    return_counts=True)`` of the sorted vertex pairs gives, from integer sorts of the keys with
    each half-edge's index packed in their low bits (no argsort): one sort when the pair key
    and the index fit in 62 bits, else two (by the larger vertex, then stably by the smaller:
    :func:`_order_by_edge`), else ``np.unique``."""
    halves = half_edges(np.asarray(faces, dtype=np.int64))
    lo = halves.min(axis=1)
    hi = halves.max(axis=1)
    base = np.int64(hi.max() + 1) if len(hi) else np.int64(1)
    shift = max(int(len(lo) - 1).bit_length(), 1)
    if len(lo) == 0 or int(base) >= 1 << (62 - shift):
        keys, inverse, counts = np.unique(lo * base + hi, return_inverse=True, return_counts=True)
        edges = np.column_stack([keys // base, keys % base])
        return EdgeTable(edges=edges, counts=counts, half_to_edge=inverse.ravel(), halves=halves)
    start = np.ones(len(lo), dtype=bool)
    if int(base) ** 2 < 1 << (62 - shift):
        packed = np.sort(((lo * base + hi) << shift) | np.arange(len(lo), dtype=np.int64))
        by_edge = packed & ((1 << shift) - 1)
        packed >>= shift
        start[1:] = packed[1:] != packed[:-1]
        del packed
    else:
        by_edge = _order_by_edge(lo, hi, shift)
        sorted_lo, sorted_hi = lo[by_edge], hi[by_edge]
        start[1:] = (sorted_lo[1:] != sorted_lo[:-1]) | (sorted_hi[1:] != sorted_hi[:-1])
        del sorted_lo, sorted_hi
    first = by_edge[start]
    counts = np.diff(np.append(np.flatnonzero(start), len(lo)))
    inverse = np.empty(len(lo), dtype=np.int64)
    inverse[by_edge] = np.cumsum(start) - 1
    return EdgeTable(edges=np.column_stack([lo[first], hi[first]]), counts=counts, half_to_edge=inverse,
                     halves=halves, by_edge=by_edge)


def _order_by_edge(lo: np.ndarray, hi: np.ndarray, shift: int) -> np.ndarray:
    """The half-edge indices (H,) ordered by (lo, hi, index), lo/hi (H,) their vertex pairs:
    a sort by (hi, index), then one by (lo, rank in the first), each an integer sort of a value
    with the index (below 2**shift) in its low bits — a two-digit radix order of the pairs."""
    mask = (1 << shift) - 1
    index = np.arange(len(lo), dtype=np.int64)
    by_hi = np.sort((hi << shift) | index) & mask
    by_lo = np.sort((lo[by_hi] << shift) | index) & mask
    return by_hi[by_lo]


def euler_characteristic(n_vertices: int, faces: np.ndarray) -> int:
    """V - E + F of a mesh whose vertices are all referenced."""
    return int(n_vertices - len(edge_table(faces).edges) + len(faces))


def bbox_diagonal(vertices: np.ndarray) -> float:
    if len(vertices) == 0:
        return 0.0
    return float(np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0)))


# ----------------------------------------------------------------------------------------
# cleaning
def merge_vertices(vertices: np.ndarray, faces: np.ndarray, tolerance: float) -> tuple[np.ndarray, np.ndarray]:
    """Weld vertices closer than ``tolerance`` (metres or the file's unit); returns (V', F)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    if len(vertices) == 0:
        return vertices, faces
    pairs = cKDTree(vertices).query_pairs(tolerance, output_type="ndarray")
    if len(pairs) == 0:
        return vertices, faces
    n = len(vertices)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    # keep the first vertex of each cluster as its representative
    first = np.full(label.max() + 1, n, dtype=np.int64)
    np.minimum.at(first, label, np.arange(n))
    return vertices, first[label][faces]


def drop_degenerate(vertices: np.ndarray, faces: np.ndarray, area_tolerance: float) -> np.ndarray:
    """Faces with three distinct vertices and an area above ``area_tolerance``; duplicates removed."""
    distinct = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])
    faces = faces[distinct]
    faces = faces[face_areas(vertices, faces) > area_tolerance]
    # the same triangle twice (either winding) would make its edges non-manifold
    _, first = np.unique(np.sort(faces, axis=1), axis=0, return_index=True)
    return faces[np.sort(first)]


def compact(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Drop unreferenced vertices: (vertices', faces', kept vertex indices)."""
    mask = np.zeros(len(vertices), dtype=bool)
    mask[faces.ravel()] = True
    used = np.flatnonzero(mask)
    remap = np.full(len(vertices), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    return vertices[used], remap[faces], used


def face_components(faces: np.ndarray, *, through_vertices: bool = False) -> np.ndarray:
    """(F,) component label of each face; faces connect through shared edges (or vertices)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    n_faces = len(faces)
    if n_faces == 0:
        return np.zeros(0, dtype=np.int64)
    if through_vertices:
        # face -- vertex incidence graph; faces are the first n_faces nodes
        rows = np.repeat(np.arange(n_faces), 3)
        cols = faces.ravel() + n_faces
        size = n_faces + int(faces.max()) + 1
    else:
        table = edge_table(faces)
        if table.by_edge is None:
            rows = np.tile(np.arange(n_faces), 3)
            cols = table.half_to_edge + n_faces
            size = n_faces + len(table.edges)
        else:
            # face -- face through each edge two faces share (the two halves are adjacent in
            # by_edge); parts are labelled by their lowest face either way
            edge = table.half_to_edge[table.by_edge]
            pair = np.flatnonzero(edge[1:] == edge[:-1])
            rows, cols = table.by_edge[pair] % n_faces, table.by_edge[pair + 1] % n_faces
            size = n_faces
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(size, size))
    n_labels, label = connected_components(graph, directed=False)
    label = label[:n_faces]
    if np.count_nonzero(np.bincount(label, minlength=n_labels)) == n_labels:
        return label.astype(np.int64, copy=False)      # every part holds a face: already dense
    # relabel densely over faces only (a vertex no face uses is a part of its own)
    _, dense = np.unique(label, return_inverse=True)
    return dense.ravel()


def keep_largest_component(faces: np.ndarray, *, what: str = "mesh") -> np.ndarray:
    """Faces of the edge-connected component with most faces; warns how many were dropped."""
    label = face_components(faces)
    if len(label) == 0:
        return faces
    sizes = np.bincount(label)
    if len(sizes) > 1:
        keep = label == int(np.argmax(sizes))
        dropped = int(len(faces) - keep.sum())
        warnings.warn(f"the {what} has {len(sizes)} connected parts: kept the largest "
                      f"({int(keep.sum())} faces), dropped {dropped} faces", SskWarning, stacklevel=2)
        return faces[keep]
    return faces


def crop_faces(vertices: np.ndarray, faces: np.ndarray, crop) -> np.ndarray:
    """Faces whose three vertices lie inside ``crop = (xmin, xmax, ymin, ymax, zmin, zmax)``."""
    lo = np.array(crop[0::2], dtype=float)
    hi = np.array(crop[1::2], dtype=float)
    inside = np.all((vertices >= lo) & (vertices <= hi), axis=1)
    return faces[inside[faces].all(axis=1)]


def boundary_loop_labels(boundary: np.ndarray) -> tuple[np.ndarray, int]:
    """Loop label of each boundary half-edge (loops = components of the boundary graph)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    if len(boundary) == 0:
        return np.zeros(0, dtype=np.int64), 0
    verts, inverse = np.unique(boundary, return_inverse=True)
    inverse = inverse.reshape(boundary.shape)
    n = len(verts)
    graph = coo_matrix((np.ones(len(boundary)), (inverse[:, 0], inverse[:, 1])), shape=(n, n))
    n_loops, label = connected_components(graph, directed=False)
    return label[inverse[:, 0]], int(n_loops)


def boundary_pinches(boundary: np.ndarray, n_vertices: int) -> np.ndarray:
    """Vertices where the boundary touches itself (more than two boundary edges)."""
    degree = np.bincount(boundary.ravel(), minlength=n_vertices)
    return np.flatnonzero(degree > 2)


def orientation_consistent(table: EdgeTable) -> bool:
    """True when every interior edge is walked once in each direction."""
    halves = table.halves
    forward = halves[:, 0] < halves[:, 1]
    interior = table.counts[table.half_to_edge] == 2
    n_forward = np.bincount(table.half_to_edge[interior & forward], minlength=len(table.edges))
    return bool(np.all(n_forward[table.counts == 2] == 1))


def orient_consistently(faces: np.ndarray) -> np.ndarray:
    """Re-wind faces so that neighbours walk their shared edge in opposite directions.

    A two-colouring of the face graph: a breadth-first tree from each component's first
    face, each face flipped iff its parent is flipped XOR the two walk their edge the same
    way. Edges that still disagree afterwards mean a non-orientable surface (checked by the
    caller).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import breadth_first_order

    faces = np.asarray(faces, dtype=np.int64)
    n_faces = len(faces)
    table = edge_table(faces)
    interior = np.flatnonzero(table.counts == 2)
    order_halves = np.argsort(table.half_to_edge, kind="stable")
    first_half = np.searchsorted(table.half_to_edge[order_halves], interior)
    h1, h2 = order_halves[first_half], order_halves[first_half + 1]
    f1, f2 = h1 % n_faces, h2 % n_faces
    same_way = table.halves[h1, 0] == table.halves[h2, 0]     # both faces walk it a -> b
    graph = coo_matrix((np.ones(len(f1)), (f1, f2)), shape=(n_faces, n_faces)).tocsr()
    graph = graph + graph.T
    relation = coo_matrix((same_way.astype(float) + 1.0, (f1, f2)), shape=(n_faces, n_faces)).tocsr()
    relation = relation + relation.T                           # 2 = same way, 1 = opposite
    parent = np.arange(n_faces)
    visited = np.zeros(n_faces, dtype=bool)
    for start in range(n_faces):
        if visited[start]:
            continue
        order, pred = breadth_first_order(graph, start, directed=False, return_predecessors=True)
        visited[order] = True
        parent[order[1:]] = pred[order[1:]]
    child = np.flatnonzero(parent != np.arange(n_faces))
    flip = np.zeros(n_faces, dtype=bool)
    if len(child):
        flip[child] = np.asarray(relation[child, parent[child]]).ravel() == 2.0
    # XOR along each tree path to its root by pointer doubling (log depth rounds)
    ancestor = parent.copy()
    for _ in range(int(np.ceil(np.log2(max(n_faces, 2)))) + 1):
        flip = flip ^ flip[ancestor]
        ancestor = ancestor[ancestor]
    out = faces.copy()
    out[flip] = out[flip][:, ::-1]
    return out


def fill_holes(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Close every boundary loop but the longest with a fan around the loop's centroid.

    The fan triangle of a boundary half-edge (a, b) is (b, a, c): it walks the edge the other
    way, so the patch keeps the mesh's winding. Returns (vertices', faces', holes filled).
    Fans suit the small, roughly convex holes of scans; a large non-convex hole may fold.
    """
    boundary = edge_table(faces).boundary
    label, n_loops = boundary_loop_labels(boundary)
    if n_loops <= 1:
        return vertices, faces, 0
    seg = np.linalg.norm(vertices[boundary[:, 1]] - vertices[boundary[:, 0]], axis=1)
    outer = int(np.argmax(np.bincount(label, weights=seg)))
    inner = label != outer
    holes = np.unique(label[inner])
    slot = np.full(n_loops, -1, dtype=np.int64)
    slot[holes] = np.arange(len(holes))
    counts = np.bincount(label[inner], minlength=n_loops)[holes]
    sums = np.zeros((len(holes), 3))
    np.add.at(sums, slot[label[inner]], vertices[boundary[inner, 0]])
    centroids = sums / counts[:, None]
    centre_index = len(vertices) + slot[label[inner]]
    fan = np.column_stack([boundary[inner, 1], boundary[inner, 0], centre_index])
    return np.vstack([vertices, centroids]), np.vstack([faces, fan]), int(len(holes))


# ----------------------------------------------------------------------------------------
def check_disk(vertices: np.ndarray, faces: np.ndarray, *, fill: bool = False,
               what: str = "mesh") -> tuple[np.ndarray, np.ndarray, int]:
    """Check (and with ``fill`` repair) that the mesh is one oriented disk.

    Returns (vertices, faces, holes filled). Raises :class:`GeometryError` for a closed mesh,
    non-manifold edges, a boundary that touches itself, several boundary loops (holes) or an
    Euler characteristic other than 1 (handles).
    """
    if len(faces) == 0:
        raise GeometryError(f"the {what} has no faces left; check `crop` or the input file")
    table = edge_table(faces)
    non_manifold = int(np.count_nonzero(table.counts > 2))
    if non_manifold:
        raise GeometryError(f"the {what} has {non_manifold} non-manifold edges (shared by more than two "
                            f"faces); repair it (e.g. in MeshLab) or `crop` away the bad part")
    boundary = table.boundary
    if len(boundary) == 0:
        raise GeometryError(f"the {what} is closed (watertight); cut it open or crop it to the part "
                            f"to draw on (`crop` xmin,xmax,ymin,ymax,zmin,zmax)")
    if not orientation_consistent(table):
        faces = orient_consistently(faces)
        table = edge_table(faces)
        if not orientation_consistent(table):
            raise GeometryError(f"the {what} is not orientable (its faces cannot be wound "
                                f"consistently); crop it to a simpler part")
        boundary = table.boundary
    filled = 0
    _, n_loops = boundary_loop_labels(boundary)
    if n_loops > 1:
        if not fill:
            raise GeometryError(f"the {what} has {n_loops - 1} hole(s) ({n_loops} boundary loops) but must "
                                f"be a disk; use `fill_holes` to close them, or `crop` around a hole-free part")
        vertices, faces, filled = fill_holes(vertices, faces)
        table = edge_table(faces)
        boundary = table.boundary
        _, n_loops = boundary_loop_labels(boundary)
        if np.any(table.counts > 2) or n_loops != 1:
            raise GeometryError(f"filling the {what}'s holes did not give a disk ({n_loops} boundary loops "
                                f"left); `crop` around a hole-free part")
    pinches = boundary_pinches(boundary, len(vertices))
    if len(pinches):
        raise GeometryError(f"the {what}'s boundary touches itself at {len(pinches)} vertices, so it is "
                            f"not a disk; `crop` away that part or repair the mesh")
    chi = int(np.count_nonzero(np.bincount(faces.ravel(), minlength=len(vertices))) - len(table.edges)
              + len(faces))
    if chi != 1:
        genus = (1 - chi) // 2
        raise GeometryError(f"the {what} is not a disk: Euler characteristic {chi} (one boundary loop, "
                            f"so {genus} handle(s)); cut it open or `crop` to the part to draw on")
    return vertices, faces, filled


def remove_boundary_pinches(faces: np.ndarray, n_vertices: int, *, rounds: int = 20) -> np.ndarray:
    """Peel boundary faces at vertices where the boundary touches itself, until none is left."""
    for _ in range(rounds):
        table = edge_table(faces)
        boundary = table.boundary
        pinches = boundary_pinches(boundary, n_vertices)
        if len(pinches) == 0:
            break
        on_boundary = (table.counts[table.half_to_edge] == 1).reshape(3, -1).any(axis=0)
        at_pinch = np.isin(faces, pinches).any(axis=1)
        faces = faces[~(on_boundary & at_pinch)]
        if len(faces):
            faces = keep_largest_component_quiet(faces)
    return faces


def keep_largest_component_quiet(faces: np.ndarray) -> np.ndarray:
    label = face_components(faces)
    if len(label) == 0:
        return faces
    return faces[label == int(np.argmax(np.bincount(label)))]


def faces_away(vertices: np.ndarray, faces: np.ndarray, viewpoint, cross: np.ndarray | None = None) -> bool:
    """True when most of the area of ``faces`` (F, 3) (area-weighted winding normals ``cross``
    (F, 3), computed when not given) faces away from the point ``viewpoint`` (3,)."""
    cross = face_cross(vertices, faces) if cross is None else cross
    to_view = np.asarray(viewpoint, dtype=float) - vertices[faces].mean(axis=1)
    length = np.linalg.norm(to_view, axis=1, keepdims=True)
    to_view = np.divide(to_view, length, out=np.zeros_like(to_view), where=length > 0)
    return bool(np.sum(np.einsum("ij,ij->i", cross, to_view)) < 0)


def orient_toward(vertices: np.ndarray, faces: np.ndarray, viewpoint) -> tuple[np.ndarray, np.ndarray]:
    """Flip the whole mesh's winding when most of its area faces away from ``viewpoint``.

    Returns (faces, unit vertex normals) with face and vertex normals agreeing.
    """
    normals = vertex_normals(vertices, faces)
    if viewpoint is not None and faces_away(vertices, faces, viewpoint):
        faces = faces[:, ::-1].copy()
        normals = -normals
    return faces, normals


def merge_tolerance(vertices: np.ndarray) -> float:
    """Vertex weld distance: ``MERGE_TOLERANCE`` per metre of bounding-box diagonal (>= the floor)."""
    return T.MERGE_TOLERANCE * max(1.0, bbox_diagonal(vertices))


def degenerate_area(vertices: np.ndarray) -> float:
    """Face area below which a triangle is degenerate, scaled with the squared bbox diagonal."""
    return T.DEGENERATE_AREA * max(1.0, bbox_diagonal(vertices)) ** 2
