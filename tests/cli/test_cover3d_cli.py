"""``ssk cover --coverage 3d|slab --lift`` through the command line (issue 13): bad input is one
line and exit 2 saying what can be reached; a tall drawing plans with the lift."""

from __future__ import annotations

import numpy as np
import pytest

from ssk_cli import artifacts as A
from tests.conftest import assert_one_line_error, run_ssk
from tests.unit.test_cover import make_poses, make_wall, polyline


@pytest.fixture(scope="module")
def tall(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cover3d")
    wall = make_wall("plane", length=3.0, height=3.6)
    A.save(make_poses(wall, [polyline([(0.5, 0.6), (1.1, 0.6)]), polyline([(0.8, 2.5), (1.4, 2.5)])]),
           folder / "tall.h5")
    A.save(make_poses(wall, [polyline([(0.5, 0.6), (1.0, 3.4)])]), folder / "too_tall.h5")
    return folder


@pytest.mark.parametrize("lift,fragment", [("0,0", "empty"), ("1,0.5", "empty"), ("-0.3,1", "below"),
                                           ("0", "2 comma-separated"), ("a,b", "2 comma-separated")])
def test_bad_lift_is_one_line(tall, tmp_path, lift, fragment):
    out = tmp_path / "p.h5"
    proc = run_ssk("cover", tall / "tall.h5", "--lift", lift, "-o", out, "--no-ik")
    assert_one_line_error(proc, "--lift", fragment)
    assert not out.exists()


def test_lift_needs_3d_and_coverage_is_checked(tall, tmp_path):
    out = tmp_path / "p.h5"
    assert_one_line_error(run_ssk("cover", tall / "tall.h5", "--coverage", "slab", "--lift", "0,1", "-o", out),
                          "--coverage 3d")
    assert_one_line_error(run_ssk("cover", tall / "tall.h5", "--coverage", "4d", "-o", out), "3d or slab")
    assert not out.exists()


def test_out_of_reach_says_what_can_be_reached(tall, tmp_path):
    out = tmp_path / "p.h5"
    err = assert_one_line_error(run_ssk("cover", tall / "tall.h5", "-o", out), "out of the arm's reach",
                                "--lift 0,ZMAX")
    assert "0.40..1.80 m" in err
    err = assert_one_line_error(run_ssk("cover", tall / "too_tall.h5", "--lift", "0,1", "-o", out),
                                "above", "0.40..2.80 m with the lift at 0..1 m")
    assert not out.exists()


def test_a_tall_drawing_plans_with_the_lift(tall, tmp_path):
    out = tmp_path / "p.h5"
    proc = run_ssk("cover", tall / "tall.h5", "--lift", "0,1", "--solver", "ilp", "--universe", "drawing", "-o", out)
    assert proc.returncode == 0, proc.stderr.decode()
    plan = A.load(out, A.Plan)
    assert plan.coverage == "3d" and plan.lift_min == 0.0 and plan.lift_max == 1.0
    assert plan.reachable_fraction == 1.0 and np.all(plan.point_base >= 0)
    assert np.all((plan.base_lift >= 0) & (plan.base_lift <= 1.0)) and plan.base_lift.max() > 0.5
    assert "lift" in proc.stderr.decode()
    folder = tmp_path / "cell"
    assert run_ssk("export", out, "-o", folder).returncode == 0
