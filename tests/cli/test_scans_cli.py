"""`ssk surface` of registered scans through the real command line (issue 23)."""

from __future__ import annotations

import numpy as np
import pytest

from ssk_cli import artifacts as A
from tests.conftest import assert_one_line_error, run_ssk
from tests.unit.test_scans import SITE, column_case, write_las, write_ply


@pytest.fixture(scope="module")
def issue_column(tmp_path_factory):
    """The issue's cloud: a column of radius 1 m at the origin scanned from outside (y ≈ -1),
    a plain binary PLY of x, y, z."""
    rng = np.random.default_rng(2)
    a = -np.pi / 2 + rng.uniform(-1.0, 1.0, 20000)
    r = 1.0 + rng.normal(0, 0.001, len(a))
    points = np.column_stack([r * np.cos(a), r * np.sin(a), rng.uniform(0, 2.0, len(a))])
    path = tmp_path_factory.mktemp("issue") / "cloud.ply"
    path.write_bytes(write_ply(points))
    return path


def outward_share(surface):
    radial = surface.vertices[:, :2] / np.linalg.norm(surface.vertices[:, :2], axis=1, keepdims=True)
    return float(np.mean(np.einsum("ij,ij->i", surface.vertex_normals[:, :2], radial) > 0.9))


def test_the_issue_column_with_the_robots_viewpoint_succeeds_facing_it(issue_column, tmp_path):
    out = tmp_path / "s.h5"
    proc = run_ssk("surface", issue_column, "--viewpoint", "0,-3,1.3", "-o", out, check=True)
    s = A.load(out, A.Surface)
    assert outward_share(s) == 1.0 and s.side == "viewpoint"
    assert "side: viewpoint (100 % of the area faces it)" in proc.stderr.decode()


def test_the_issue_column_without_viewpoint_says_it_guessed_the_convex_side(issue_column, tmp_path):
    out = tmp_path / "s.h5"
    proc = run_ssk("surface", issue_column, "-o", out, check=True)
    s = A.load(out, A.Surface)
    assert outward_share(s) == 1.0 and s.side == "guess" and s.side_agreement > 0.95
    err = proc.stderr.decode()
    assert "side: guess (normals on the convex side" in err and "warning" not in err.lower()


def test_a_scanner_option_per_station_and_site_coordinates(tmp_path):
    points, owner, stations, _ = column_case(2)
    points = points[owner < 2]
    scan, out = tmp_path / "c.laz", tmp_path / "s.h5"
    scan.write_bytes(write_las(points, compress=True))
    args = [a for st in stations for a in ("--scanner", ",".join(f"{c:.3f}" for c in st))]
    proc = run_ssk("surface", scan, *args, "-o", out, check=True)
    s = A.load(out, A.Surface)
    np.testing.assert_allclose(s.site_origin, [500_000, 5_000_000, 200])
    radial = (s.vertices + s.site_origin - SITE)[:, :2]
    radial /= np.linalg.norm(radial, axis=1, keepdims=True)
    assert np.median(np.einsum("ij,ij->i", s.vertex_normals[:, :2], radial)) > 0.99
    err = proc.stderr.decode()
    assert "side: station (2 stations" in err and "site coordinates less 500000,5000000,200" in err
    proc = run_ssk("surface", scan, "--scanner", "1,2", "-o", out)
    assert_one_line_error(proc, "--scanner expects 3")


@pytest.mark.parametrize("suffix, data, fragment", [
    ("e57", b"ASTM-E57" + b"\0" * 100, "not a readable E57 file"),
    ("las", b"LASF" + b"\1" * 50, "not a readable LAS/LAZ file"),
    ("pcd", b"VERSION 0.7\nFIELDS x y z\nPOINTS 5\nDATA binary\n", "not a readable PCD file"),
    ("e57", b"", "is empty"),
])
def test_bad_scanner_files_exit_2_with_one_line(tmp_path, suffix, data, fragment):
    scan = tmp_path / f"bad.{suffix}"
    scan.write_bytes(data)
    assert_one_line_error(run_ssk("surface", scan, "-o", tmp_path / "s.h5"), fragment)


def test_a_station_file_names_the_stations_and_their_scan_ids(tmp_path):
    """--scanner FILE (.csv, .json): the stations of a LAZ whose point_source_id says which
    saw each point, listed out of order with their ids; each point's station is the one its id
    names (checked against the cloud's own owner labels), the side is the stations'."""
    import json

    from ssk_cli.surface import load as L
    from ssk_cli.surface.scanners import read_scan

    points, owner, stations, _ = column_case(3)
    scan, out = tmp_path / "c.laz", tmp_path / "s.h5"
    scan.write_bytes(write_las(points, owner, compress=True))
    order = [2, 0, 1]
    csv = tmp_path / "stations.csv"
    csv.write_text("# station file\nscan,x,y,z\n" + "".join(
        f"{k + 7},{stations[k][0]:.4f},{stations[k][1]:.4f},{stations[k][2]:.4f}\n" for k in order))
    listed = tmp_path / "stations.json"
    listed.write_text(json.dumps([{"scan": k + 7, "x": stations[k][0], "y": stations[k][1], "z": stations[k][2]}
                                  for k in order]))
    for sidecar in (csv, listed):
        proc = run_ssk("surface", scan, "--scanner", sidecar, "-o", out, check=True)
        s = A.load(out, A.Surface)
        assert s.side == "station" and "side: station (3 stations" in proc.stderr.decode()
        radial = (s.vertices + s.site_origin - SITE)[:, :2]
        radial /= np.linalg.norm(radial, axis=1, keepdims=True)
        assert np.median(np.einsum("ij,ij->i", s.vertex_normals[:, :2], radial)) > 0.99
    parsed = read_scan("c.laz", scan.read_bytes(), "laz")
    station_of = L._scan_index_stations("c.laz", parsed, 3, [k + 7 for k in order])
    np.testing.assert_array_equal(station_of, [order.index(k) for k in owner])


@pytest.mark.parametrize("name, text, fragment", [
    ("s.csv", "", "holds no station"),
    ("s.csv", "1,2\n", "2 numbers"),
    ("s.csv", "1,2,3\n4,5,6,7\n", "some stations give a scan id"),
    ("s.csv", "1,1,2,3\n1,4,5,6\n", "distinct integers"),
    ("s.csv", "x,y,z\n1,2,zz\n", "line 2"),
    ("s.json", "{\"x\": 1}", "must be a list"),
    ("s.json", "[[1, 2]]", "entry 0"),
    ("s.json", "[1, 2", "not valid JSON"),
])
def test_bad_station_files_exit_2_with_one_line(tmp_path, name, text, fragment):
    cloud = tmp_path / "c.laz"
    points, owner, _, _ = column_case(2)
    cloud.write_bytes(write_las(points, owner, compress=True))
    sidecar = tmp_path / name
    sidecar.write_text(text)
    proc = run_ssk("surface", cloud, "--scanner", sidecar, "-o", tmp_path / "s.h5")
    assert_one_line_error(proc, fragment)
    assert not (tmp_path / "s.h5").exists()
