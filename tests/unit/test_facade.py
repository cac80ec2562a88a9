"""Facade scale: summaries that count one thing each, pictures and pages decimated to what the
eye can see, and plan files written before an attribute was declared still read."""

from __future__ import annotations

import numpy as np
import pytest

from tests.unit.test_sim_resume import two_base_plan


def test_the_plan_title_says_what_draws_and_what_reaching_the_wall_takes():
    from ssk_cli.render.plan import plan_title

    plan = two_base_plan()
    plan.cover_size, plan.solver, plan.universe = 4, "ilp", "surface"
    title = plan_title(plan)
    assert title.startswith("Plan: 2 base poses draw the drawing;")
    assert "reaching the whole wall takes 4 base poses (ILP cover), 2 of which draw nothing" in title
    assert "to reach the whole wall" not in title


def test_the_plan_title_counts_the_cover_poses_that_draw_among_the_cover():
    """make demo's plan: its one drawing base pose is none of the wall's 4 cover poses, so the
    title may not say "3 of which draw nothing" (all 4 do)."""
    from ssk_cli.render.plan import plan_title

    plan = two_base_plan()
    plan.cover_size, plan.solver, plan.universe = 4, "ilp", "surface"
    plan.cover_pose = np.array([[1.0, -0.7, 1.5], [2.0, -0.7, 1.5], [3.0, -0.7, 1.5], [4.0, -0.7, 1.5]])
    assert "takes 4 base poses (ILP cover), none of them draws" in plan_title(plan)
    plan.cover_pose[1] = plan.base_pose[1]
    assert "takes 4 base poses (ILP cover), 3 of which draw nothing" in plan_title(plan)
    plan.cover_pose[2] = plan.base_pose[0]
    plan.cover_pose = plan.cover_pose[1:3]
    plan.cover_size = 2
    assert plan_title(plan).endswith("split between bases (ILP cover of the whole wall)")


def test_the_cover_summary_names_the_cover_and_its_lower_bound():
    from ssk_cli.cli.plan import cover_wording

    text = cover_wording("greedy", 103, 83, False, 103, "surface")
    assert text == ("the wall's cover has 103 base poses (greedy; any cover from the same candidates needs >= 83, "
                    "LP bound: at most 20 too many)")
    assert "optimal" in cover_wording("ilp", 4, 4, True, 5, "surface")


def test_decimate_keeps_one_point_per_cell_of_every_occupied_cell():
    from ssk_cli.render.plan import decimate

    xy = np.random.default_rng(0).uniform(0, 1, (20000, 2))
    keep = decimate(xy, 0.05)
    cells = {tuple(c) for c in np.floor((xy - xy.min(axis=0)) / 0.05).astype(int)}
    kept = [tuple(c) for c in np.floor((xy[keep] - xy.min(axis=0)) / 0.05).astype(int)]
    assert len(kept) == len(set(kept)) == len(cells)


def test_page_lines_keep_their_ends_and_one_point_per_step():
    from ssk_cli.view.scene import polylines

    t = np.linspace(0, 1, 1001)
    line = np.column_stack([t, np.zeros_like(t), np.zeros_like(t)])
    out = polylines(line, [(0, 1000)], step=0.05)[:-1]
    assert np.allclose(out[0], line[0]) and np.allclose(out[-1], line[-1])
    assert 20 <= len(out) <= 22
    assert np.all(np.diff(out[:, 0]) <= 0.05 + 1e-3)
    assert len(polylines(line, [(0, 1000)])) == 1002             # no step: every point


def test_a_plan_written_before_an_attribute_was_declared_still_reads(tmp_path):
    import h5py

    from ssk_cli import artifacts as A

    plan = two_base_plan()
    path = tmp_path / "old.h5"
    A.save(plan, path)
    with h5py.File(path, "r+") as f:                 # as a writer that did not know pen_swaps wrote it
        del f.attrs["pen_swaps"]
        subs = {name: str(f[name].attrs[A.DIGEST_ATTR]) for name in ("poses", "reach")}
        prov = f.attrs["provenance"]
        prov = prov.decode() if isinstance(prov, bytes) else str(prov)
        f.attrs[A.DIGEST_ATTR] = A.content_digest(plan, prov, subs, set(f.attrs.keys()))
    back = A.load(path)
    assert back.pen_swaps == 0
    with h5py.File(path, "r+") as f:                 # a changed value is still caught
        f.attrs["seams"] = 99
    with pytest.raises(A.ArtifactError, match="corrupted"):
        A.load(path)


def test_one_session_of_a_plan_passes_simulates_plan_check():
    from ssk_cli.plan import sessions as S
    from ssk_cli.sim.run import check_plan

    plan = two_base_plan()
    plan.visit_session, plan.session_time = np.array([0, 1]), np.array([60.0, 70.0])
    one = S.session_plan(plan.validate(), 1).validate()
    assert one.session == 1 and np.count_nonzero(one.point_base < 0) == 22 and set(one.point_base[22:]) == {0}
    check_plan(one)
    with pytest.raises(Exception, match="incomplete"):
        plan.point_base[0] = -1
        check_plan(plan)
