"""Property tests (hypothesis) of ``place``: any drawing inside Ω lands on the surface.

Random walls (planes, cylinder sections, bumpy columns and the other test canvases, moved
rigidly) are unwrapped; random drawings are made of points drawn inside random Ω triangles, or
of random strokes scaled with ``fit``. Every pose must lie on its face's plane, inside that
triangle, at the 3-D point whose barycentric coordinates are those of its uv in the UV triangle
(the map is affine per face), with a unit normal toward the robot and a pen z axis of −normal;
on the analytic walls it must also lie on the analytic surface.
"""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from ssk_cli import artifacts as A
from ssk_cli.surface.canvas import make_canvas, to_ply_bytes
from ssk_cli.surface.load import load_surface
from ssk_cli.surface.place import place
from ssk_cli.surface.unwrap import unwrap
from tests.unit.test_unwrap import cylinder_section, vertical_plane

SETTINGS = settings(max_examples=40, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
ON_PLANE = 1e-6     # metres
IN_TRIANGLE = 1e-7  # barycentric slack


def moved(surface: A.Surface, yaw: float, shift) -> A.Surface:
    """The surface turned by ``yaw`` about the world z axis and shifted by ``shift`` (metres)."""
    rot = Rotation.from_euler("z", yaw).as_matrix()
    return surface.replace(vertices=surface.vertices @ rot.T + np.asarray(shift), vertex_normals=surface.vertex_normals @ rot.T)


@st.composite
def walls(draw):
    """(surface, facing, analytic check or None, motion): a random wall facing the robot at −y
    before the rigid motion; ``facing`` is that direction after it (unit, horizontal)."""
    kind = draw(st.sampled_from(["plane", "cylinder", "bumpy_cylinder", "column", "curved", "wave", "bumpy_column"]))
    event(kind)
    analytic = None
    if kind == "plane":
        w, h = draw(st.floats(0.5, 3.0)), draw(st.floats(0.5, 2.5))
        surface = vertical_plane(width=w, height=h, nu=draw(st.integers(2, 12)), nv=draw(st.integers(2, 10)))
        analytic = ("plane", None)
    elif kind in ("cylinder", "bumpy_cylinder"):
        radius, half = draw(st.floats(0.4, 3.0)), draw(st.floats(0.2, 1.2))
        bumps = draw(st.floats(0.005, 0.03)) if kind == "bumpy_cylinder" else 0.0
        nu, nv = draw(st.integers(8, 20)), draw(st.integers(3, 10))
        surface = cylinder_section(radius=radius, half_angle=half, height=draw(st.floats(0.5, 2.5)), nu=nu, nv=nv,
                                   bumps=bumps)
        # a chord of the polygonal column is within r (1 - cos(dφ/2)) of the circle
        analytic = None if bumps else ("cylinder", (radius, radius * (1 - np.cos(half / (nu - 1)))))
    else:
        canvas = kind.replace("bumpy_", "")
        width = draw(st.floats(0.6, 3.0))
        bumps = draw(st.floats(0.005, 0.04)) if kind.startswith("bumpy") else 0.0
        vertices, faces = make_canvas(canvas, width=width, height=draw(st.floats(0.5, 2.0)),
                                      depth=draw(st.floats(0.02, 0.2)) * width, grid=(draw(st.integers(7, 19)), 6),
                                      bumps=bumps, seed=draw(st.integers(0, 3)))
        surface = load_surface("wall.ply", to_ply_bytes(vertices, faces))
    yaw, shift = draw(st.floats(-np.pi, np.pi)), draw(st.tuples(*[st.floats(-5, 5)] * 2, st.floats(0, 1)))
    rot = Rotation.from_euler("z", yaw).as_matrix()
    return moved(surface, yaw, shift), rot @ [0.0, -1.0, 0.0], analytic, (rot, np.asarray(shift))


def points_artifact(xy: np.ndarray, stroke: np.ndarray, page) -> A.Points:
    n_strokes = int(stroke.max()) + 1
    return A.Points(xy=xy, stroke=stroke, pressure=np.full(len(xy), 0.5), stroke_layer=np.zeros(n_strokes, int),
                    layer_color=["#000000"], tolerance=1e-4, max_spacing=5e-3, width=float(page[0]),
                    height=float(page[1]))


def check_on_surface(poses: A.Poses, uv: A.UV, facing: np.ndarray) -> None:
    """Every pose on its face, at its uv's affine image, normal unit and toward the robot."""
    tri3 = uv.vertices[uv.faces[poses.face]]             # (N, 3, 3)
    tri2 = uv.uv[uv.faces[poses.face]]                   # (N, 3, 2)
    # on the face's plane
    n_face = np.cross(tri3[:, 1] - tri3[:, 0], tri3[:, 2] - tri3[:, 0])
    n_face /= np.linalg.norm(n_face, axis=1, keepdims=True)
    assert np.abs(np.einsum("nd,nd->n", poses.position - tri3[:, 0], n_face)).max() < ON_PLANE
    # barycentric coordinates of the uv in the UV triangle (a 2x2 solve per pose)
    m2 = np.stack([tri2[:, 1] - tri2[:, 0], tri2[:, 2] - tri2[:, 0]], axis=2)   # (N, 2, 2)
    w12 = np.linalg.solve(m2, (poses.uv - tri2[:, 0])[..., None])[..., 0]
    bary = np.c_[1 - w12.sum(axis=1), w12]
    assert bary.min() > -IN_TRIANGLE, "a pose's uv lies outside its face's UV triangle"
    # inside the 3-D triangle, at the same barycentric coordinates (least squares on the plane)
    m3 = np.stack([tri3[:, 1] - tri3[:, 0], tri3[:, 2] - tri3[:, 0]], axis=2)   # (N, 3, 2)
    gram = np.einsum("nki,nkj->nij", m3, m3)
    rhs = np.einsum("nki,nk->ni", m3, poses.position - tri3[:, 0])
    w12_3d = np.linalg.solve(gram, rhs[..., None])[..., 0]
    assert np.c_[1 - w12_3d.sum(axis=1), w12_3d].min() > -IN_TRIANGLE
    assert np.allclose(w12_3d, w12, atol=1e-6)
    # unit normals toward the robot; the pen's z axis is −normal
    assert np.allclose(np.linalg.norm(poses.normal, axis=1), 1.0, atol=1e-9)
    assert (poses.normal @ facing > 0).all()  # every test wall faces the robot: n·facing > 0 on it
    pen_z = Rotation.from_quat(poses.quaternion).as_matrix()[:, :, 2]
    assert np.allclose(pen_z, -poses.normal, atol=1e-9)


def check_analytic(poses: A.Poses, analytic, motion) -> None:
    if analytic is None:
        return
    rot, shift = motion
    local = (poses.position - shift) @ rot          # back to the wall's own frame
    kind, data = analytic
    if kind == "plane":
        assert np.abs(local[:, 1]).max() < 1e-9
    else:
        radius, chord_gap = data
        r = np.hypot(local[:, 0], local[:, 1])
        assert r.max() <= radius + 1e-9 and r.min() >= radius - chord_gap - 1e-9


@SETTINGS
@given(wall=walls(), data=st.data())
def test_points_inside_omega_land_on_their_faces(wall, data):
    surface, facing, analytic, motion = wall
    uv = unwrap(surface, method=data.draw(st.sampled_from(["lscm", "projection"])))
    rng = np.random.default_rng(data.draw(st.integers(0, 2**31)))
    n = data.draw(st.integers(1, 60))
    # points drawn uniformly inside random Ω triangles (corners and edges included)
    faces = rng.integers(0, len(uv.faces), n)
    bary = rng.dirichlet([1.0, 1.0, 1.0], n)
    bary[: n // 5] = np.eye(3)[rng.integers(0, 3, n // 5)]  # some exactly on a vertex
    target = np.einsum("nk,nkd->nd", bary, uv.uv[uv.faces[faces]])
    stroke = np.sort(rng.integers(0, max(1, n // 7), n))
    stroke = np.unique(stroke, return_inverse=True)[1]
    lo, hi = uv.uv.min(axis=0), uv.uv.max(axis=0)
    page = hi - lo
    # the page [0, W] × [0, H] is Ω's box: with its centre at Ω's box centre, xy + lo = uv
    poses = place(points_artifact(target - lo, stroke, page), uv, center=tuple(lo + page / 2))
    poses.validate()
    check_on_surface(poses, uv, facing)
    check_analytic(poses, analytic, motion)
    # the drawing points themselves land where they were asked to (densify only adds points)
    ask = np.linalg.norm(poses.uv[:, None, :] - target[None, :, :], axis=2).min(axis=0)
    assert ask.max() < 1e-9
    assert len(poses.position) >= n


@SETTINGS
@given(wall=walls(), data=st.data())
def test_fitted_random_drawings_land_on_the_surface(wall, data):
    surface, facing, analytic, motion = wall
    uv = unwrap(surface, method="lscm")
    n_strokes = data.draw(st.integers(1, 4))
    polylines = [np.array(data.draw(st.lists(st.tuples(st.floats(0, 1), st.floats(0, 1)), min_size=1, max_size=12)))
                 for _ in range(n_strokes)]
    xy = np.concatenate(polylines) * data.draw(st.floats(0.01, 10.0))
    stroke = np.concatenate([np.full(len(p), k) for k, p in enumerate(polylines)])
    margin = data.draw(st.sampled_from([0.0, 0.01]))
    rotate = data.draw(st.floats(-180, 180))
    poses = place(points_artifact(xy, stroke, (0.0, 0.0)), uv, fit=True, margin=margin, rotate_deg=rotate)
    poses.validate()
    check_on_surface(poses, uv, facing)
    check_analytic(poses, analytic, motion)
    assert np.array_equal(np.unique(poses.stroke), np.arange(n_strokes))
