"""Stage options declared once (ssk_cli/options.py): checks, and the CLI generated from them."""

import dataclasses
import inspect

import pytest
import typer.main

from ssk_cli.errors import UsageError
from ssk_cli.options import describe, spec_of
from ssk_cli.plan.options import CoverOptions
from ssk_cli.robot.options import ReachOptions
from ssk_cli.drawing.options import DrawingOptions
from ssk_cli.sim.options import LocalizeOptions, SimOptions
from ssk_cli.surface.options import LoadingOptions, PlaceOptions, SurfaceOptions, UnwrapOptions

#: (options class, command name) of every command whose options are generated from a class
GENERATED = [(CoverOptions, "cover"), (SimOptions, "simulate"), (ReachOptions, "reach"),
             (DrawingOptions, "strokes"), (DrawingOptions, "map"), (SurfaceOptions, "surface"),
             (LoadingOptions, "unwrap"), (LoadingOptions, "map"), (PlaceOptions, "place"), (PlaceOptions, "map"),
             (UnwrapOptions, "unwrap"), (UnwrapOptions, "map"),
             (LocalizeOptions, "localize")]


def _click_command(name):
    from ssk_cli.cli import app

    return typer.main.get_command(app).commands[name]


@pytest.mark.parametrize("cls,name", GENERATED)
def test_the_cli_defaults_are_the_cores(cls, name):
    params = {p.name: p for p in _click_command(name).params}
    flagged = [f for f in cls.fields() if spec_of(f).flag]
    assert flagged, "no option of the class reaches the command line"
    for field in flagged:
        param = params[field.name]
        value = param.default
        if isinstance(field.default, tuple):
            value = None if value is None else tuple(float(v) for v in value.split(","))
        assert value == field.default, field.name
        assert spec_of(field).flag.split("/")[0] in param.opts
        assert param.help == spec_of(field).help


@pytest.mark.parametrize("cls,name", GENERATED)
def test_every_option_has_help_and_a_unit_where_it_is_a_length_or_time(cls, name):
    for row in describe(cls):
        assert row["help"], row["keyword"]
        if row["flag"] and row["metavar"] in ("M", "S", "M/S") and row["keyword"] != "outlier_std":  # S deviations
            assert any(w in row["help"] for w in ("m,", "metres", "m/s", "seconds", "m (", ", m;")), row["keyword"]
        if row["flag"] and row["metavar"] in ("N", "HZ", "DEG") and row["keyword"] not in (
                "candidates", "workers", "from_run", "colors", "max_pixels"):                     # counts
            assert any(w in row["help"] for w in ("newtons", "Hz", "degrees")), row["keyword"]


def test_checks_name_the_option_and_parse_text():
    assert CoverOptions(lift="0,1").check().lift == (0.0, 1.0)
    assert CoverOptions(solver="ILP").check().solver == "ilp"
    import numpy as np

    assert CoverOptions(candidates=np.int64(50)).check().candidates == 50     # numpy scalars are numbers
    assert type(CoverOptions(candidates=np.int64(50)).check().candidates) is int
    cases = [({"solver": "lp"}, "`solver` must be greedy or ilp"),
             ({"candidates": 0}, r"`candidates` must lie in \[1, 200000\]"),
             ({"candidates": 2.5}, "`candidates` must be a whole number"),
             ({"speed": 0.0}, r"`speed` must lie in \(0, 0.5\]"),
             ({"model_error": float("nan")}, "`model_error` must be a finite number"),
             ({"time_limit": "60"}, "`time_limit` must be a number"),
             ({"lift": "0,x"}, "`lift` wants 2 comma-separated finite numbers ZMIN,ZMAX"),
             ({"lift": (0.0, float("inf"))}, "`lift` must hold finite numbers"),
             ({"lift": (1.0, 0.5)}, "travel is empty"),
             ({"lift": (0.0, 0.5, 1.0)}, "`lift` wants 2 numbers, got 3"),
             ({"lift": (0.0, 1.0), "coverage": "slab"}, "`lift` needs `coverage` 3d"),
             ({"model_error": 0.05, "pen_lift": 0.03}, "`pen_lift` 0.03 m is below `model_error`"),
             ({"model_error": 0.5}, r"`pen_lift` must be a length in \(0, 0.5\] m, got 0.52")]
    for values, message in cases:
        with pytest.raises(UsageError, match=message):
            CoverOptions(**values).check()


def test_of_applies_overrides_and_refuses_unknown_keywords():
    base = CoverOptions(solver="ilp")
    assert CoverOptions.of(base, candidates=10) == dataclasses.replace(base, candidates=10)
    assert CoverOptions.of() == CoverOptions()
    with pytest.raises(TypeError):
        CoverOptions.of(base, no_such_option=1)


def test_plan_cover_declares_no_default_of_its_own():
    from ssk_cli.plan.cover import plan_cover

    parameters = inspect.signature(plan_cover).parameters
    assert list(parameters) == ["poses", "reach", "options", "seed", "overrides"]
    assert CoverOptions().parameters()["lift"] is None
    assert CoverOptions(lift=(0.0, 1.0)).parameters()["lift"] == [0.0, 1.0]


@pytest.mark.parametrize("function,cls,inputs", [
    ("ssk_cli.sim.run.simulate", SimOptions, ["plan", "options", "true_surface", "seed", "progress", "urdf", "gains",
                                              "sensor", "overrides"]),
    ("ssk_cli.robot.reach.compute_reach", ReachOptions, ["options", "urdf", "pen_length", "tip", "seed", "restarts",
                                                         "overrides"]),
    ("ssk_cli.drawing.load.read_drawing", DrawingOptions, ["name", "data", "options", "width", "height", "seed",
                                                           "overrides"]),
    ("ssk_cli.surface.load.load_surface_report", SurfaceOptions, ["name", "data", "options", "overrides"]),
    ("ssk_cli.surface.place.place", PlaceOptions, ["points", "uv", "options", "max_points", "overrides"]),
    ("ssk_cli.sim.registration.localize_scan", LocalizeOptions, ["points_sensor", "plan", "base", "options",
                                                                 "scanner_pose", "overrides"]),
])
def test_the_core_takes_the_options_object_and_declares_no_knob_of_its_own(function, cls, inputs):
    """The stage's knobs are the class's fields; the function's other parameters are its inputs."""
    import importlib

    module, _, name = function.rpartition(".")
    parameters = inspect.signature(getattr(importlib.import_module(module), name)).parameters
    assert list(parameters) == inputs
    assert not set(parameters) & {f.name for f in cls.fields()}


def test_simulate_and_reach_checks_name_the_option():
    cases = [(SimOptions, {"controller": "pid"}, "`controller` must be impedance or position"),
             (SimOptions, {"force": 0.0}, r"`force` must lie in \[0.01, 50\]"),
             (SimOptions, {"rate": 300.0}, r"`rate` must lie in \[400, 10000\]"),
             (SimOptions, {"base_error": "0.03"}, "`base_error` wants 2 comma-separated finite numbers XY,YAW"),
             (SimOptions, {"base_error": (-0.01, 0.0)}, r"`base_error` must lie in \[0, inf\)"),
             (SimOptions, {"sensor_pose": "0,0,1"}, "`sensor_pose` wants 6 comma-separated finite numbers"),
             (SimOptions, {"workers": 0}, r"`workers` must lie in \[1, 64\]"),
             (ReachOptions, {"cone_deg": 90.0}, r"`cone_deg` must lie in \[0, 90\)"),
             (ReachOptions, {"z_range": (1.2, 1.0)}, "ZMIN <= ZMAX"),
             (ReachOptions, {"z_range": (0.0, 200.0)}, "at most 100 m"),
             (ReachOptions, {"resolution": 0.001}, r"`resolution` must lie in \[0.005, 0.5\]")]
    for cls, values, message in cases:
        with pytest.raises(UsageError, match=message):
            cls(**values).check()
    assert ReachOptions(cone_deg=89.9).check().cone_deg == 89.9          # the open end is open, no more
    assert SimOptions(sensor_pose="0,0,1,0,0.3,0").check().sensor_pose == (0.0, 0.0, 1.0, 0.0, 0.3, 0.0)


def test_the_sensor_and_the_speed_follow_the_options_else_the_robot_and_the_plan():
    from types import SimpleNamespace

    from ssk_cli.robot.model import SENSOR_POSE
    from ssk_cli.sim.scan import Sensor

    assert SimOptions().sensor().pose == tuple(SENSOR_POSE)
    mount = (0.0, 0.0, 1.0, 0.0, 0.3, 0.0)
    assert SimOptions(sensor_pose=mount).sensor(Sensor(noise=0.01)) == Sensor(pose=mount, noise=0.01)
    assert SimOptions().draw_speed(SimpleNamespace(draw_speed=0.08)) == 0.08
    assert SimOptions().draw_speed(SimpleNamespace(draw_speed=0.0)) == 0.05      # a plan of before cover --speed
    assert SimOptions(speed=0.1).draw_speed(SimpleNamespace(draw_speed=0.08)) == 0.1


def test_an_option_may_not_hide_a_method_of_the_options_object():
    from dataclasses import dataclass

    from ssk_cli.options import Options, option

    with pytest.raises(TypeError, match="check"):
        @dataclass(frozen=True)
        class Bad(Options):
            check: bool = option(True, "would hide Options.check")


def test_drawing_loading_placing_and_localizing_checks_name_the_option():
    cases = [(SurfaceOptions, {"crop": "1,0,0,1,0,1"}, "`crop` wants xmin,xmax"),
             (SurfaceOptions, {"crop": "1,2,3"}, "`crop` expects 6 comma-separated numbers, got 3"),
             (SurfaceOptions, {"viewpoint": "a,b,c"}, "`viewpoint` expects 3 comma-separated numbers"),
             (SurfaceOptions, {"crop_plane": "0,0,0,0,0,0,1"}, "`crop_plane` wants X,Y,Z,NX,NY,NZ,D with a non-zero"),
             (SurfaceOptions, {"voxel": -0.01}, "`voxel` must be a positive length"),
             (SurfaceOptions, {"smooth": False, "smooth_radius": 0.02}, "contradict"),
             (SurfaceOptions, {"scanner": ["1,2,3", "1,2"]}, "`scanner` expects 3"),
             (SurfaceOptions, {"outlier_std": -1.0}, r"`outlier_std` must lie in \[0, inf\)"),
             (SurfaceOptions, {"max_edge": 0.0}, "`max_edge` must be a positive length"),
             (PlaceOptions, {"center": "1"}, "`center` expects 2"),
             (PlaceOptions, {"rotate_deg": float("nan")}, "`rotate_deg` must be a finite number"),
             (LocalizeOptions, {"base_error": (0.0, 2.0)}, r"`base_error` must lie in \(0, inf\)"),
             (LocalizeOptions, {"base_error": (2.0, 2.0)}, "odometry errors are at most 1 m"),
             (LocalizeOptions, {"sensor_pose": "0,0,20,0,0,0"}, "puts the sensor 20 m from the base"),
             (SimOptions, {"sensor_pose": "0,0,20,0,0,0"}, "puts the sensor 20 m from the base")]
    for cls, values, message in cases:
        with pytest.raises(UsageError, match=message):
            cls(**values).check()
    o = SurfaceOptions(scanner=["1,2,3", (4, 5, 6)], smooth_radius=0.02).check()
    assert o.scanner == ((1.0, 2.0, 3.0), (4.0, 5.0, 6.0)) and o.smoothing() == 0.02
    assert SurfaceOptions(scanner=[]).check().scanner is None
    assert SurfaceOptions.of_loading(LoadingOptions(units="mm")).units == "mm"
    assert LoadingOptions(voxel=0.01, smooth=False).given() == ["voxel", "smooth"]
    assert DrawingOptions(layers=["#ff0000"]).check().layers == ("#ff0000",)
    assert LocalizeOptions().check().mount((1, 2, 3, 0, 0, 0)) == (1.0, 2.0, 3.0, 0.0, 0.0, 0.0)
    assert LocalizeOptions(sensor_pose="0,0,1,0,0.3,0").check().mount(None) == (0.0, 0.0, 1.0, 0.0, 0.3, 0.0)


def test_simulate_and_localize_share_one_declaration_of_each_bound():
    """The odometry and sensor-mount bounds are written once (sim/options.py), not in the CLI."""
    import pathlib

    import ssk_cli

    root = pathlib.Path(ssk_cli.__file__).parent
    for constant in ("BASE_ERROR_MAX_XY", "SENSOR_POSE_MAX_OFFSET"):
        users = sorted(str(p.relative_to(root)) for p in root.rglob("*.py")
                       if constant in p.read_text() and p.name != "tolerances.py")
        assert users == ["sim/options.py"], (constant, users)
