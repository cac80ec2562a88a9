"""Colour planning: which base visits draw which colours, so that pen changes are few.

Each pen-down run draws one layer (colour). A base pose draws its runs in one block per colour.
Two ways to go through the bases (in their order along the wall):

* **base-major**: one visit per base, all its colours there. The colours of a base are
  chained to its neighbours: it starts with the colour the previous base ended with, when it
  has it, and ends with one the next base has, so the changes are at most L·J − 1 and
  usually fewer.
* **colour-major**: one pass along the bases per colour, serpentine (every other pass runs
  backwards, so a pass starts where the last one ended); L − 1 pen changes, but a base is
  visited once per colour it draws (more driving).

:func:`plan_colors` prices both with the caller's base-travel model plus ``pen_change_time``
per change and keeps the cheaper. All functions are pure.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

MODES = ("base-major", "colour-major", "auto")


@dataclass
class ColorPlan:
    """visits: (base, [colours drawn, in order]) per base visit in execution order; mode;
    pen_changes along the visits; cost in seconds (travel + pen changes) of each mode tried."""

    visits: list
    mode: str
    pen_changes: int
    costs: dict


def run_layers(pieces: np.ndarray, stroke: np.ndarray, stroke_layer: np.ndarray) -> np.ndarray:
    """Layer (P,) of each stroke piece (P, 3) = (base, first pose, last pose): its stroke's."""
    if not len(pieces):
        return np.zeros(0, np.int64)
    return np.asarray(stroke_layer, dtype=np.int64)[np.asarray(stroke)[pieces[:, 1]]]


def count_changes(colors: list[int]) -> int:
    """Pen changes along a list of colours drawn in order (the first pen is not a change)."""
    return int(sum(1 for a, b in zip(colors[:-1], colors[1:]) if a != b))


def base_major(bases: list[int], colors_at: dict) -> list:
    """One visit per base in ``bases`` order; each base's colours (set ``colors_at[b]``)
    chained to its neighbours'. Returns [(base, [colours])]."""
    visits, last = [], None
    for k, b in enumerate(bases):
        here = sorted(colors_at[b])
        nxt = set(colors_at[bases[k + 1]]) if k + 1 < len(bases) else set()
        first = last if last in here else None
        rest = [c for c in here if c != first]
        # end on a colour the next base also draws (not the first, unless it is alone)
        ending = [c for c in rest if c in nxt]
        if ending:
            rest.remove(ending[0])
            rest.append(ending[0])
        order = ([first] if first is not None else []) + rest
        visits.append((b, order))
        last = order[-1]
    return visits


def color_major(bases: list[int], colors_at: dict, colors: list[int]) -> list:
    """One pass per colour (in ``colours`` order) over the bases that draw it, serpentine;
    [(base, [colour])] per visit."""
    visits, forward = [], True
    for c in colors:
        mine = [b for b in bases if c in colors_at[b]]
        if not mine:
            continue
        for b in (mine if forward else mine[::-1]):
            visits.append((b, [c]))
        forward = not forward
    return visits


def _color_order(bases: list[int], colors_at: dict) -> list[int]:
    """Colours by their first base along the wall, then by number: passes start near each other."""
    first = {}
    for k, b in enumerate(bases):
        for c in colors_at[b]:
            first.setdefault(c, k)
    return sorted(first, key=lambda c: (first[c], c))


def plan_colors(bases: list[int], colors_at: dict, pen_change_time: float,
                travel_time: Callable[[list[int]], float], mode: str = "auto") -> ColorPlan:
    """The visits that draw every base's colours (see the module doc).

    bases : base indices in execution order; colors_at : base → set of layers drawn there;
    pen_change_time : s per pen change; travel_time : seconds the base needs to drive through
    a list of base indices (visits) in order; mode : "base-major", "colour-major" or "auto"
    (the cheaper of the two; base-major on a tie)."""
    tried = {}
    options = {"base-major": base_major(bases, colors_at)}
    n_colors = len(set().union(*[set(colors_at[b]) for b in bases])) if bases else 0
    if n_colors > 1 and len(bases) > 1:
        options["colour-major"] = color_major(bases, colors_at, _color_order(bases, colors_at))
    best = None
    for name, visits in options.items():
        if mode != "auto" and name != mode:
            continue
        changes = count_changes([c for _, cs in visits for c in cs])
        cost = travel_time([b for b, _ in visits]) + pen_change_time * changes
        tried[name] = cost
        if best is None or cost < best[2] - 1e-9:
            best = (name, visits, cost, changes)
    if best is None:            # colour-major asked where it is the same as base-major
        visits = options["base-major"]
        changes = count_changes([c for _, cs in visits for c in cs])
        best = ("base-major", visits, 0.0, changes)
    return ColorPlan(visits=best[1], mode=best[0], pen_changes=best[3], costs=tried)
