"""The plan picture's per-base height bands (issue 13): every pose a visit draws lies inside the
band shown for it — checked against the plan's own poses and assignment, a 3-D plan with a lift."""

from __future__ import annotations

import numpy as np
import pytest

from ssk_cli.plan.cover import plan_cover
from ssk_cli.render.plan import height_bands, render_plan
from ssk_cli.robot import reach_table as RT
from tests.unit.test_cover import make_poses, make_wall, polyline


# the stock 3-D reach table built once per test run (tests/conftest.py stock_table)
pytestmark = pytest.mark.usefixtures("stock_table")


def test_each_visit_draws_inside_the_height_band_the_picture_shows():
    wall = make_wall("plane", length=3.0, height=2.6)
    strokes = [polyline([(0.8, 0.6), (0.8, 2.3)]), polyline([(2.0, 0.6), (2.2, 2.3)])]
    poses = make_poses(wall, strokes)
    reach, _ = RT.cached_table_reach()
    plan, _ = plan_cover(poses, reach, coverage="3d", lift=(0.0, 0.8), universe="drawing", seed=0,
                         candidates=300, model_error=0.0)
    bands = height_bands(plan)
    lo, hi = RT.from_reach(reach).height_band(0.0)
    assert np.allclose(bands[:, 1] - bands[:, 0], hi - lo)
    assert np.allclose(bands[:, 0] - lo, plan.base_lift)
    z = plan.poses.position[:, 2]
    for k in range(len(plan.base_pose)):
        mine = z[plan.point_base == k]
        assert mine.size == 0 or (mine.min() >= bands[k, 0] - 1e-9 and mine.max() <= bands[k, 1] + 1e-9)
    assert np.ptp(plan.base_lift) > 0            # the drawing needs more than one height setting
    fig = render_plan(plan, view="3d")
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert any("lift" in t and "reaches" in t for t in labels)
