"""The scanner formats surveyors deliver, read with the libraries made for them, into one
:class:`Scan`: the points in the file's frame and, where the file records them, the positions
of the stations (scanner setups) that saw them.

- ``.e57`` (ASTM E2807, every terrestrial scanner exports it) through **pye57** (libE57Format):
  each ``data3D`` scan with a ``pose`` is one station; its pose (rotation quaternion w, x, y, z and
  translation) takes the scan's own points (cartesian, or spherical range/azimuth/elevation)
  into the file's frame, and its translation is the station (a scan without a pose is a merged
  cloud already in the file's frame: no station). Points flagged invalid are dropped.
  libE57Format reads only named files, so the bytes go to a private temporary file (the one
  file this module writes; removed when read).
- ``.las`` / ``.laz`` (ASPRS LAS 1.0-1.4, airborne and mobile LiDAR) through **laspy**, with
  **lazrs** as its LAZ backend: the scaled ``x y z``; LAS records no sensor position, so the
  stations come from ``--scanner``; its ``point_source_id``, when it holds one id per given
  station, says which station saw each point.
- ``.pcd`` (PCL) through **pypcd4**: fields ``x y z``; the header's ``VIEWPOINT tx ty tz qw qx
  qy qz`` is the sensor's pose in the points' frame (PCL's ``sensor_origin_``), so ``tx ty tz``
  is a station. ``VIEWPOINT 0 0 0 1 0 0 0`` is PCL's default, written when nothing is known,
  and is not taken for a station.

Every reader turns what its library raises on a damaged file into one :class:`InputError` line
naming the file and the format. Reading costs about what the library costs (measured in
``benchmarks/bench_cloud_cli.py``, section ``scan_formats``).
"""

from __future__ import annotations

import io
import os
import tempfile
from dataclasses import dataclass, field

import numpy as np

from ..errors import EmptyInputError, InputError

SCAN_SUFFIXES = ("e57", "las", "laz", "pcd")

#: PCL's VIEWPOINT when no sensor pose is known (tx ty tz qw qx qy qz)
PCD_DEFAULT_VIEWPOINT = (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)


@dataclass
class Scan:
    """A point cloud as a file holds it.

    points : (N, 3) float64, the file's coordinates and unit.
    stations : (S, 3) float64, scanner positions recorded in the file (same frame and unit);
    (0, 3) when it records none. station_of : (N,) int64 index into ``stations`` of the
    station that saw each point, or None when the file does not say. scan_index : (N,) int64,
    a per-point scan id field without positions (LAS ``point_source_id``), or None.
    recorded : where the stations come from: ``"station"`` (per-scan poses), ``"header"`` (one
    sensor position in the header), ``""`` (none).
    """

    points: np.ndarray
    stations: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    station_of: np.ndarray | None = None
    scan_index: np.ndarray | None = None
    recorded: str = ""
    format: str = ""


def read_scan(name: str, data: bytes, kind: str) -> Scan:
    """The :class:`Scan` of a ``kind`` (one of :data:`SCAN_SUFFIXES`) file's ``name`` and bytes."""
    if not data:
        raise EmptyInputError(f"{name} is empty; give a .{kind} point cloud")
    reader = {"e57": read_e57, "las": read_las, "laz": read_las, "pcd": read_pcd}[kind]
    scan = reader(name, data)
    if len(scan.points) == 0:
        raise EmptyInputError(f"{name} holds no points; check the file")
    return scan


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0][:200]}" if text else type(exc).__name__


def read_e57(name: str, data: bytes) -> Scan:
    """E57 through pye57: every scan's points in the file's frame, its pose's translation a
    station, ``station_of`` the scan each point belongs to."""
    import pye57

    if not data.startswith(b"ASTM-E57"):
        raise InputError(f"{name} is not an E57 file (it does not start with the E57 signature 'ASTM-E57'); "
                         f"check the file or export it again as E57")
    handle, path = tempfile.mkstemp(suffix=".e57", prefix=".ssk-")
    try:
        with os.fdopen(handle, "wb") as out:
            out.write(data)
        points, stations, owner = [], [], []
        try:
            e57 = pye57.E57(path)
            try:
                for index in range(e57.scan_count):
                    header = e57.get_header(index)
                    scan = e57.read_scan(index, transform=True, ignore_missing_fields=True)
                    xyz = np.column_stack([scan["cartesianX"], scan["cartesianY"], scan["cartesianZ"]])
                    points.append(np.asarray(xyz, dtype=np.float64))
                    if header.has_pose():        # no pose: a merged cloud, its origin no scanner
                        stations.append(np.asarray(header.translation, dtype=np.float64).reshape(3))
                    owner.append(np.full(len(xyz), len(stations) - 1 if header.has_pose() else -1, np.int64))
            finally:
                e57.close()
        except Exception as exc:       # libE57Format raises E57Exception, pye57 ValueError/Exception
            raise InputError(f"{name} is not a readable E57 file ({_first_line(exc)}); check the file or "
                             f"export it again") from None
    finally:
        try:
            os.unlink(path)
        except OSError:
            pass
    if not points:
        raise EmptyInputError(f"{name} holds no scans (its data3D is empty); check the file")
    if not stations:
        return Scan(points=np.concatenate(points), format="e57")
    return Scan(points=np.concatenate(points), stations=np.array(stations), station_of=np.concatenate(owner),
                recorded="station", format="e57")


def read_las(name: str, data: bytes) -> Scan:
    """LAS/LAZ through laspy (LAZ decompressed by lazrs): the scaled coordinates, and
    ``point_source_id`` as ``scan_index`` when it holds more than one id."""
    import laspy

    if not data.startswith(b"LASF"):
        raise InputError(f"{name} is not a LAS/LAZ file (it does not start with the signature 'LASF'); check "
                         f"the file")
    try:
        las = laspy.read(io.BytesIO(data))
        points = np.column_stack([np.asarray(las.x, dtype=np.float64), np.asarray(las.y, dtype=np.float64),
                                  np.asarray(las.z, dtype=np.float64)])
        source = np.asarray(las.point_source_id, dtype=np.int64)
    except Exception as exc:            # laspy.errors.LaspyException, lazrs errors, truncated buffers
        raise InputError(f"{name} is not a readable LAS/LAZ file ({_first_line(exc)}); check the file or "
                         f"export it again") from None
    many = len(source) and source.min() != source.max()
    return Scan(points=points, scan_index=source if many else None, format="las")


def read_pcd(name: str, data: bytes) -> Scan:
    """PCD through pypcd4: ``x y z``, and the VIEWPOINT's translation as the one station
    unless it is PCL's default."""
    from pypcd4 import PointCloud

    if not data.lstrip()[:1] in (b"#", b"V", b"F"):
        raise InputError(f"{name} is not a PCD file (its header does not start with '# .PCD' or VERSION/FIELDS); "
                         f"check the file")
    try:
        cloud = PointCloud.from_fileobj(io.BytesIO(data))
        fields = cloud.fields
        if not {"x", "y", "z"} <= set(fields):
            raise InputError(f"{name} has fields {' '.join(fields)} but no x y z; a PCD cloud needs them")
        points = np.asarray(cloud.numpy(("x", "y", "z")), dtype=np.float64)
        viewpoint = tuple(float(v) for v in cloud.metadata.viewpoint)
        if points.shape != (cloud.points, 3):
            raise ValueError(f"{cloud.points} points declared, {len(points)} read")
    except InputError:
        raise
    except Exception as exc:            # pydantic.ValidationError on a bad header, ValueError on short data
        raise InputError(f"{name} is not a readable PCD file ({_first_line(exc)}); check the file or export "
                         f"it again") from None
    if np.allclose(viewpoint, PCD_DEFAULT_VIEWPOINT):
        return Scan(points=points, format="pcd")
    return Scan(points=points, stations=np.array([viewpoint[:3]]), station_of=np.zeros(len(points), np.int64),
                recorded="header", format="pcd")


#: the suffixes of a ``--scanner`` sidecar file (one station per line or entry)
STATION_FILE_SUFFIXES = ("csv", "json")


def read_stations(name: str, data: bytes) -> tuple[np.ndarray, np.ndarray | None]:
    """Scanner stations from a sidecar file's ``name`` (``.csv`` or ``.json``) and bytes:
    (positions (S, 3) float64, the file's frame and unit; scan ids (S,) int64 or None).

    CSV: one station a line, ``X,Y,Z`` or ``SCAN,X,Y,Z`` (SCAN an integer id, the LAS
    ``point_source_id`` of the points that station saw); blank lines, ``#`` comments and one
    header line of words (``x,y,z``) are skipped. JSON: a list of ``[X, Y, Z]``, ``[SCAN, X, Y,
    Z]`` or objects ``{"x": X, "y": Y, "z": Z, "scan": SCAN}`` (``scan`` optional). Every
    station of a file gives a scan id or none does; ids are distinct. A bad file is one
    InputError naming the file and the line or entry."""
    kind = name.lower().rsplit(".", 1)[-1]
    if kind not in STATION_FILE_SUFFIXES:
        raise InputError(f"{name}: a station file is .csv or .json, not '.{kind}'")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{name} is not a UTF-8 text file of stations") from None
    rows = _station_rows_json(name, text) if kind == "json" else _station_rows_csv(name, text)
    if not rows:
        raise EmptyInputError(f"{name} holds no station; give one 'X,Y,Z' (or 'SCAN,X,Y,Z') per line")
    widths = {len(r) for r in rows}
    if len(widths) > 1:
        raise InputError(f"{name}: some stations give a scan id and some do not; give it for all or none")
    table = np.array(rows, dtype=float)
    if not np.all(np.isfinite(table)):
        raise InputError(f"{name}: a station has a coordinate that is not a finite number")
    if widths == {3}:
        return table, None
    ids = table[:, 0]
    if np.any(ids != np.round(ids)) or len(np.unique(ids)) != len(ids):
        raise InputError(f"{name}: the scan ids (first column) must be distinct integers")
    return table[:, 1:], ids.astype(np.int64)


def _station_rows_csv(name: str, text: str) -> list[list[float]]:
    rows = []
    for number, line in enumerate(text.splitlines(), start=1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        cells = [c.strip() for c in line.replace(";", ",").split(",")]
        try:
            values = [float(c) for c in cells]
        except ValueError:
            if not rows and all(c.replace("_", "").isalpha() for c in cells):
                continue                                  # a header line: x,y,z or scan,x,y,z
            raise InputError(f"{name}, line {number}: '{line[:60]}' is not X,Y,Z or SCAN,X,Y,Z numbers") from None
        if len(values) not in (3, 4):
            raise InputError(f"{name}, line {number}: {len(values)} numbers; a station is X,Y,Z or SCAN,X,Y,Z")
        rows.append(values)
    return rows


def _station_rows_json(name: str, text: str) -> list[list[float]]:
    import json

    try:
        entries = json.loads(text)
    except ValueError as exc:
        raise InputError(f"{name} is not valid JSON ({exc}); give a list of [X, Y, Z] or "
                         "{\"x\": X, \"y\": Y, \"z\": Z, \"scan\": ID}") from None
    if not isinstance(entries, list):
        raise InputError(f"{name}: the JSON must be a list of stations")
    rows = []
    for k, entry in enumerate(entries):
        if isinstance(entry, dict):
            keys = ["scan", "x", "y", "z"] if "scan" in entry else ["x", "y", "z"]
            values = [entry.get(key) for key in keys]
        else:
            values = entry if isinstance(entry, list) else [entry]
        if len(values) not in (3, 4) or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                for v in values):
            raise InputError(f"{name}: entry {k} is not [X, Y, Z], [SCAN, X, Y, Z] or "
                             "{\"x\": X, \"y\": Y, \"z\": Z, \"scan\": ID} numbers")
        rows.append([float(v) for v in values])
    return rows
