"""Scanner formats (E57, LAS, LAZ, PCD, PLY) and the drawing side of registered scans.

The clouds are written by each format's own library (pye57, laspy with lazrs, pypcd4) — the
second truth for the readers — from analytic walls in site coordinates far from the origin,
scanned from several stations; the side ssk decides is checked against the known geometry: a
column's outward radial direction, the inside of a concave wall around its scanner.
"""

from __future__ import annotations

import io
import warnings

import numpy as np
import pytest

from ssk_cli.errors import GeometryError, InputError, SskWarning
from ssk_cli.surface import scanners as SC
from ssk_cli.surface.load import load_surface_report

SITE = np.array([500_000.0, 5_000_000.0, 200.0])        # UTM-like easting, northing, height


# ----------------------------------------------------------------------------------------
# walls and stations (site coordinates)
def arc_scan(radius, centre, stations, *, inside=False, half_angle=0.55, height=2.0, per_station=12000,
             noise=0.001, seed=0):
    """Points of a vertical cylinder (``radius``, axis through ``centre``) as each station
    sees it: the part of the surface within ``half_angle`` rad of the station's direction from
    the axis (``inside``: the station stands inside and sees the concave side). Returns
    (points (N, 3), station index (N,), outward radial direction (N, 3))."""
    rng = np.random.default_rng(seed)
    points, owner, radial = [], [], []
    for k, s in enumerate(stations):
        d = np.arctan2(s[1] - centre[1], s[0] - centre[0])
        a = d + rng.uniform(-half_angle, half_angle, per_station)
        r = radius + rng.normal(0, noise, per_station)
        z = centre[2] + rng.uniform(0, height, per_station)
        points.append(np.column_stack([centre[0] + r * np.cos(a), centre[1] + r * np.sin(a), z]))
        radial.append(np.column_stack([np.cos(a), np.sin(a), np.zeros_like(a)]))
        owner.append(np.full(per_station, k))
    return np.concatenate(points), np.concatenate(owner), np.concatenate(radial)


def column_case(n_stations=3):
    """A column of radius 1 m seen from outside by stations 3.5 m from its axis."""
    centre = SITE
    angles = np.deg2rad([-90, -60, -120][:n_stations])
    stations = [centre + [3.5 * np.cos(a), 3.5 * np.sin(a), 1.5] for a in angles]
    points, owner, radial = arc_scan(1.0, centre, stations)
    return points, owner, np.array(stations), radial          # the drawing side: outward


def concave_case():
    """A concave wall of radius 3 m (an apse) scanned from one station inside, 1 m off its axis."""
    centre = SITE + [20.0, 30.0, 0.0]
    station = centre + [0.0, 1.0, 1.5]
    rng = np.random.default_rng(4)
    a = np.deg2rad(90) + rng.uniform(-0.7, 0.7, 30000)
    z = centre[2] + rng.uniform(0, 2.5, 30000)
    r = 3.0 + rng.normal(0, 0.001, 30000)
    points = np.column_stack([centre[0] + r * np.cos(a), centre[1] + r * np.sin(a), z])
    inward = -np.column_stack([np.cos(a), np.sin(a), np.zeros_like(a)])
    return points, np.zeros(len(points), int), station[None], inward   # the drawing side: inward


def rotation_z(yaw):
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


# ----------------------------------------------------------------------------------------
# writers: each format's own library
def write_e57(path, points, owner, stations, *, pose=True):
    """One E57 scan per station, its points in the scanner's frame (yawed by 30° k), its pose
    (quaternion w x y z, translation) taking them to the site frame."""
    import pye57

    e57 = pye57.E57(str(path), mode="w")
    for k, station in enumerate(stations):
        yaw = np.deg2rad(30.0 * k)
        mine = points[owner == k]
        local = (mine - station) @ rotation_z(yaw) if pose else mine
        data = {"cartesianX": local[:, 0].copy(), "cartesianY": local[:, 1].copy(), "cartesianZ": local[:, 2].copy()}
        q = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
        e57.write_scan_raw(data, rotation=q if pose else np.array([1.0, 0, 0, 0]),
                           translation=station if pose else np.zeros(3))
    e57.close()
    return path.read_bytes()


def write_las(points, owner=None, *, compress=False):
    import laspy

    header = laspy.LasHeader(point_format=3, version="1.4")
    header.offsets = np.floor(points.min(axis=0))
    header.scales = np.array([1e-4, 1e-4, 1e-4])
    las = laspy.LasData(header)
    las.x, las.y, las.z = points[:, 0], points[:, 1], points[:, 2]
    if owner is not None:
        las.point_source_id = (owner + 7).astype(np.uint16)      # ids need not start at 0
    buffer = io.BytesIO()
    las.write(buffer, do_compress=compress)
    return buffer.getvalue()


def write_pcd(points, viewpoint=None):
    from pypcd4 import PointCloud

    cloud = PointCloud.from_points(points, ("x", "y", "z"), (np.float64, np.float64, np.float64))
    if viewpoint is not None:
        cloud = PointCloud(cloud.metadata.model_copy(update={"viewpoint": (*viewpoint, 1.0, 0.0, 0.0, 0.0)}),
                           cloud.pc_data)
    buffer = io.BytesIO()
    cloud.save(buffer)
    return buffer.getvalue()


def write_ply(points, comment=None):
    head = "ply\nformat binary_little_endian 1.0\n" + (f"comment {comment}\n" if comment else "") + \
        f"element vertex {len(points)}\nproperty double x\nproperty double y\nproperty double z\nend_header\n"
    return head.encode() + np.asarray(points, "<f8").tobytes()


def side_of(surface, report, truth_points, truth_side):
    """Median cosine between the surface normals and the known drawing side at the nearest
    generated point."""
    from scipy.spatial import cKDTree

    file_coords = surface.vertices + (surface.site_origin if surface.site_origin is not None else 0.0)
    _, nearest = cKDTree(truth_points).query(file_coords)
    return np.einsum("ij,ij->i", surface.vertex_normals, truth_side[nearest])


def quiet_load(name, data, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("error", SskWarning)       # the side decided without a warning...
        warnings.filterwarnings("ignore", "the meshed cloud has 2 connected parts", SskWarning)  # (a sliver at the rim)
        return load_surface_report(name, data, **options)


# ----------------------------------------------------------------------------------------
# readers against the writers
def test_e57_scans_come_back_in_one_frame_with_their_stations(tmp_path):
    points, owner, stations, _ = column_case()
    scan = SC.read_scan("c.e57", write_e57(tmp_path / "c.e57", points, owner, stations), "e57")
    assert scan.recorded == "station" and scan.format == "e57"
    np.testing.assert_allclose(scan.stations, stations, atol=1e-9)
    np.testing.assert_array_equal(scan.station_of, owner)
    np.testing.assert_allclose(scan.points, points, atol=1e-6)      # the poses undone to 1 µm at UTM size


def test_las_and_laz_read_the_scaled_coordinates_and_the_scan_ids():
    points, owner, _, _ = column_case()
    for compress in (False, True):
        scan = SC.read_scan("c.laz" if compress else "c.las", write_las(points, owner, compress=compress),
                            "laz" if compress else "las")
        np.testing.assert_allclose(scan.points, points, atol=0.6e-4)    # the 0.1 mm scale
        assert scan.stations.shape == (0, 3) and np.array_equal(scan.scan_index, owner + 7)


def test_pcd_viewpoint_is_a_station_and_pcls_default_is_not():
    points, _, stations, _ = column_case(1)
    scan = SC.read_scan("c.pcd", write_pcd(points, stations[0]), "pcd")
    np.testing.assert_allclose(scan.points, points)
    assert scan.recorded == "header"
    np.testing.assert_allclose(scan.stations, stations)
    plain = SC.read_scan("c.pcd", write_pcd(points), "pcd")
    assert plain.recorded == "" and len(plain.stations) == 0


# ----------------------------------------------------------------------------------------
# the side, case by case
def test_issue_column_in_site_frame_as_plain_ply_with_and_without_viewpoint():
    """The issue's case: a column of radius 1 m at the origin scanned from outside (points at
    y ≈ -1), robot at y = -3; a plain binary PLY without any station."""
    rng = np.random.default_rng(1)
    a = -np.pi / 2 + rng.uniform(-1.0, 1.0, 30000)
    z = rng.uniform(0, 2.0, 30000)
    r = 1.0 + rng.normal(0, 0.001, len(a))
    points = np.column_stack([r * np.cos(a), r * np.sin(a), z])
    outward = np.column_stack([np.cos(a), np.sin(a), np.zeros_like(a)])
    data = write_ply(points)
    s, report = quiet_load("c.ply", data, viewpoint=(0.0, -3.0, 1.3))
    assert s.side == "viewpoint" and s.side_agreement > 0.99
    assert np.all(side_of(s, report, points, outward) > 0.9)
    s, report = quiet_load("c.ply", data)                           # no viewpoint: the convex side
    assert s.side == "guess" and report["side"].guess == "convex"
    assert np.all(side_of(s, report, points, outward) > 0.9)


@pytest.mark.parametrize("fmt", ["e57", "las", "laz", "pcd", "ply"])
def test_column_from_several_stations_faces_outward_in_every_format(tmp_path, fmt):
    points, owner, stations, outward = column_case(1 if fmt in ("pcd", "ply") else 3)
    points = points[owner < len(stations)]
    owner = owner[owner < len(stations)]
    outward = outward[: len(points)]
    options = {}
    if fmt == "e57":
        data = write_e57(tmp_path / "c.e57", points, owner, stations)
        method = "station"
    elif fmt in ("las", "laz"):
        data = write_las(points, owner, compress=fmt == "laz")
        options["scanner"] = [tuple(s) for s in stations]
        method = "station"
    elif fmt == "pcd":
        data = write_pcd(points, stations[0])
        method = "header"
    else:
        data = write_ply(points, "ssk_viewpoint " + " ".join(repr(float(c)) for c in stations[0]))
        method = "header"
    s, report = quiet_load(f"c.{fmt}", data, **options)
    assert s.side == method and s.side_agreement > 0.99
    np.testing.assert_allclose(s.site_origin, [500_000, 5_000_000, 200])
    assert np.all(np.abs(s.vertices[:, :2]) < 100) and -1e-3 < s.vertices[:, 2].min() < 0.05  # foot at z = 0
    cosine = side_of(s, report, points, outward)
    assert np.median(cosine) > 0.99 and cosine.min() > 0.5
    # the robot's side on the stations' side checks out; on the other side it is refused
    robot = tuple(SITE + [0.0, -3.0, 1.3])
    assert quiet_load(f"c.{fmt}", data, viewpoint=robot, **options)[0].side == method
    with pytest.raises(GeometryError, match="wrong side"):
        load_surface_report(f"c.{fmt}", data, viewpoint=tuple(SITE + [0.0, 0.5, 1.3]), **options)


def test_scanner_inside_a_concave_wall_faces_it(tmp_path):
    points, owner, stations, inward = concave_case()
    data = write_e57(tmp_path / "apse.e57", points, owner, stations)
    s, report = quiet_load("apse.e57", data)
    assert s.side == "station" and report["side"].guess == "concave"
    assert np.median(side_of(s, report, points, inward)) > 0.99
    # the same points without the station: the shape alone guesses the convex side, wrongly
    # for an apse; --scanner or --viewpoint (inside) put it right
    las = write_las(points)
    s, report = quiet_load("apse.las", las)
    assert s.side == "guess" and np.median(side_of(s, report, points, inward)) < -0.99
    s, report = quiet_load("apse.las", las, scanner=[tuple(stations[0])])
    assert np.median(side_of(s, report, points, inward)) > 0.99
    s, report = quiet_load("apse.las", las, viewpoint=tuple(stations[0]))
    assert s.side == "viewpoint" and np.median(side_of(s, report, points, inward)) > 0.99


def test_several_scanners_assign_each_point_the_station_that_sees_it():
    """LAS without point_source_id and three --scanner stations around the column: each point
    faces the nearest station that sees it; with a scanner placed inside the column instead,
    the normals turn inward and the report says the shape disagrees."""
    points, owner, stations, outward = column_case()
    data = write_las(points)
    s, report = quiet_load("c.las", data, scanner=[tuple(p) for p in stations])
    assert s.side == "station" and report["stations"] == 3
    assert np.median(side_of(s, report, points, outward)) > 0.99
    inside = [tuple(SITE + [0.0, 0.0, 1.0])]
    s, report = quiet_load("c.las", data, scanner=inside)
    assert report["side"].guess == "concave" and report["side"].guess_agreement < 0.05
    assert np.median(side_of(s, report, points, outward)) < -0.99


# ----------------------------------------------------------------------------------------
# bad files: one clear line each
def _corrupt_e57(tmp_path):
    points, owner, stations, _ = column_case(1)
    good = bytearray(write_e57(tmp_path / "g.e57", points[:500], owner[:500], stations))
    good[2000:6000] = b"\xff" * 4000
    return bytes(good)


@pytest.mark.parametrize("name, make, fragment", [
    ("bad.e57", lambda tmp: b"ASTM-E57" + b"\0" * 2000, "not a readable E57 file"),
    ("bad.e57", _corrupt_e57, "not a readable E57 file"),
    ("bad.e57", lambda tmp: b"hello world" * 100, "not an E57 file"),
    ("bad.las", lambda tmp: write_las(column_case(1)[0][:1000])[:400], "not a readable LAS/LAZ file"),
    ("bad.laz", lambda tmp: write_las(column_case(1)[0][:1000], compress=True)[:-300],
     "not a readable LAS/LAZ file"),
    ("bad.las", lambda tmp: b"PK\x03\x04" * 100, "not a LAS/LAZ file"),
    ("bad.pcd", lambda tmp: write_pcd(column_case(1)[0][:1000])[:-100], "not a readable PCD file"),
    ("bad.pcd", lambda tmp: b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nPOINTS 3\n"
                            b"DATA ascii\n1 2 3\n", "not a readable PCD file"),
    ("bad.pcd", lambda tmp: write_pcd(column_case(1)[0][:10]).replace(b"FIELDS x y z", b"FIELDS a b c"),
     "no x y z"),
])
def test_bad_scanner_files_give_one_clear_line(tmp_path, name, make, fragment):
    data = make(tmp_path)
    with pytest.raises(InputError, match=fragment) as caught:
        load_surface_report(name, data)
    assert "\n" not in str(caught.value)


# ----------------------------------------------------------------------------------------
# several scans merged
def test_what_another_station_saw_through_is_dropped(tmp_path):
    """Two stations on the column; station 0 also saw a passer-by 0.5 m in front of the wall,
    where station 1 looked through to the wall: those points go, the wall's stay."""
    from scipy.spatial import cKDTree

    from ssk_cli.surface.merge import seen_through

    points, owner, stations, outward = column_case(2)
    points, owner = points[owner < 2], owner[owner < 2]
    wall = SITE + [np.cos(np.deg2rad(-70)), np.sin(np.deg2rad(-70)), 1.0]     # seen by both stations
    towards = (stations[1] - wall) / np.linalg.norm(stations[1] - wall)
    person = wall + 0.5 * towards + np.random.default_rng(9).uniform(-0.15, 0.15, (2000, 3))
    merged = np.vstack([points, person])
    labels = np.concatenate([owner, np.zeros(len(person), int)])
    ghost = seen_through(merged, labels, stations)
    assert ghost[len(points):].mean() > 0.95                    # the passer-by
    assert ghost[:len(points)].mean() < 0.002                   # the wall (1 mm noise, 5 cm margin)
    assert not seen_through(merged, labels, stations[:1]).any()  # one station sees through nothing
    data = write_e57(tmp_path / "two.e57", merged, labels, stations)
    s, report = quiet_load("two.e57", data)
    assert report["cloud"].n_seen_through == int(ghost.sum())
    distance, _ = cKDTree(s.vertices + s.site_origin).query(person)
    assert distance.min() > 0.2                                 # nothing of it in the mesh
    assert np.median(side_of(s, report, points, outward[: len(points)])) > 0.99


def test_crop_plane_keeps_the_wall_and_drops_what_stands_before_it():
    """A flat wall at y = 5000000 (site) with a ladder 0.6 m in front: --crop-plane through the
    wall, 0.2 m either side, keeps the wall only; a plane missing the wall is refused."""
    rng = np.random.default_rng(5)
    wall = np.column_stack([rng.uniform(0, 4, 20000), rng.normal(0, 0.001, 20000), rng.uniform(0, 3, 20000)])
    ladder = np.column_stack([rng.uniform(1.8, 2.2, 3000), rng.uniform(-0.65, -0.55, 3000), rng.uniform(0, 2, 3000)])
    points = np.vstack([wall, ladder]) + SITE
    data = write_ply(points)
    plane = (*SITE, 0.0, 1.0, 0.0, 0.2)
    s, report = quiet_load("w.ply", data, viewpoint=tuple(SITE + [2, -3, 1.5]), crop_plane=plane)
    assert report["cloud"].n_cropped == len(ladder) and report["cloud"].n_input == len(points)
    y = s.vertices[:, 1] + s.site_origin[1] - SITE[1]
    assert np.abs(y).max() < 0.01 and np.median(s.vertex_normals[:, 1]) < -0.999 and s.vertex_normals[:, 1].max() < -0.9
    with pytest.raises(GeometryError, match="crop_plane"):
        load_surface_report("w.ply", data, crop_plane=(*(SITE + [0, 5, 0]), 0.0, 1.0, 0.0, 0.2))
