"""Colour planning (plan/colors.py): blocks per colour, pen-change counts, the mode choice."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from ssk_cli.plan.colors import base_major, color_major, count_changes, plan_colors, run_layers


def flat(visits):
    return [c for _, cs in visits for c in cs]


def brute_force_changes(bases, colors_at) -> int:
    """Fewest changes of any base-major plan: every order of colours at every base."""
    best = None
    for orders in itertools.product(*[itertools.permutations(sorted(colors_at[b])) for b in bases]):
        n = count_changes([c for o in orders for c in o])
        best = n if best is None else min(best, n)
    return best


def test_count_changes():
    assert count_changes([]) == 0 and count_changes([2]) == 0
    assert count_changes([0, 0, 1, 1, 0, 2]) == 3


@pytest.mark.parametrize("seed", range(12))
def test_base_major_one_block_per_colour_and_near_the_fewest_changes(seed):
    rng = np.random.default_rng(seed)
    n_bases, n_colours = int(rng.integers(1, 6)), int(rng.integers(1, 4))
    colors_at = {b: set(rng.choice(n_colours, size=int(rng.integers(1, n_colours + 1)), replace=False).tolist())
                  for b in range(n_bases)}
    bases = list(range(n_bases))
    visits = base_major(bases, colors_at)
    assert [b for b, _ in visits] == bases
    for b, cs in visits:
        assert sorted(cs) == sorted(colors_at[b]) and len(set(cs)) == len(cs)   # one block each
    changes = count_changes(flat(visits))
    assert changes <= n_colours * n_bases - 1
    # the chaining loses at most one change per base against the best base-major order
    assert changes <= brute_force_changes(bases, colors_at) + n_bases - 1
    # ... and never changes at a base boundary when the next base has the colour it ended with
    for (_b0, c0), (b1, c1) in zip(visits[:-1], visits[1:]):
        if c0[-1] in colors_at[b1]:
            assert c1[0] == c0[-1]


def test_interleaved_three_colours_on_four_bases():
    # every base draws all three colours: base-major chains them to 3·4 − 1 − 3 = 8 changes
    colors_at = {b: {0, 1, 2} for b in range(4)}
    visits = base_major(list(range(4)), colors_at)
    assert count_changes(flat(visits)) == 4 * 2
    cm = color_major(list(range(4)), colors_at, [0, 1, 2])
    assert count_changes(flat(cm)) == 2 and len(cm) == 12
    assert [b for b, _ in cm] == [0, 1, 2, 3, 3, 2, 1, 0, 0, 1, 2, 3]     # serpentine


def test_mode_chosen_by_price():
    colors_at = {b: {0, 1} for b in range(3)}

    def travel(visits):          # 10 s per move between different bases
        return 10.0 * sum(1 for a, b in zip(visits[:-1], visits[1:]) if a != b)

    cheap_pens = plan_colors([0, 1, 2], colors_at, 1.0, travel)
    assert cheap_pens.mode == "base-major" and cheap_pens.pen_changes == 3
    dear_pens = plan_colors([0, 1, 2], colors_at, 60.0, travel)
    assert dear_pens.mode == "colour-major" and dear_pens.pen_changes == 1
    assert dear_pens.costs["colour-major"] == pytest.approx(4 * 10 + 60)
    assert dear_pens.costs["base-major"] == pytest.approx(2 * 10 + 3 * 60)
    forced = plan_colors([0, 1, 2], colors_at, 60.0, travel, mode="base-major")
    assert forced.mode == "base-major" and list(forced.costs) == ["base-major"]
    single = plan_colors([0, 1, 2], {b: {4} for b in range(3)}, 60.0, travel)
    assert single.mode == "base-major" and single.pen_changes == 0


def test_run_layers_follow_the_strokes():
    pieces = np.array([[0, 0, 3], [1, 4, 6], [0, 7, 9]])
    stroke = np.array([0, 0, 0, 0, 1, 1, 1, 2, 2, 2])
    np.testing.assert_array_equal(run_layers(pieces, stroke, np.array([2, 0, 1])), [2, 0, 1])
