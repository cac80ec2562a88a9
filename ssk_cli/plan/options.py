"""The options of ``ssk cover`` (:func:`ssk_cli.plan.cover.plan_cover`), declared once.

Each field is one option: its default (from :mod:`ssk_cli.tolerances`), unit, help text and
check; the CLI's ``cover`` command is generated from it and the plan's provenance records it
(see :mod:`ssk_cli.options`).
"""

from __future__ import annotations

from dataclasses import dataclass

from .. import tolerances as T
from ..errors import UsageError
from ..options import Options, option, parse_pair
from .sessions import parse_duration


@dataclass(frozen=True)
class CoverOptions(Options):
    """How ``ssk cover`` chooses base poses, verifies them and times the plan."""

    solver: str = option(
        "greedy", "set-cover solver: greedy (paper Algorithm 1) or ilp (exact, HiGHS, warm-started from "
        "greedy); default greedy", flag="--solver", metavar="greedy|ilp", choices=("greedy", "ilp"))
    universe: str = option(
        "surface", "points to cover: the whole wall inside the reach slab (paper) or only the drawing poses; "
        "default surface", flag="--universe", metavar="surface|drawing", choices=("surface", "drawing"))
    candidates: int = option(
        T.COVER_CANDIDATES, f"random candidate circles sampled before topping up; default {T.COVER_CANDIDATES}, "
        f"at most {T.MAX_CANDIDATES}", flag="--candidates", metavar="N", low=1, high=T.MAX_CANDIDATES)
    time_limit: float = option(
        T.COVER_TIME_LIMIT, f"ILP time limit in seconds; default {T.COVER_TIME_LIMIT:g}", flag="--time-limit",
        metavar="S", low=0.1, high=1e6)
    verify_ik: bool = option(
        True, "check every pose by IK from its base (--no-ik is faster; reachable_fraction is then 0 = not "
        "verified); default on", flag="--ik/--no-ik")
    speed_fraction: float = option(
        T.COVER_SPEED_FRACTION, "share of the arm's joint speed limits for the time estimate; default "
        f"{T.COVER_SPEED_FRACTION:g} (the paper's 20 %)", flag="--speed-fraction", metavar="F", low=0.01, high=1.0)
    base_speed: float = option(
        T.BASE_SPEED, f"mobile base driving speed, m/s; default {T.BASE_SPEED:g}", flag="--base-speed",
        metavar="M/S", low=0.01, high=5.0)
    clearance: float = option(
        T.BASE_CLEARANCE, f"how far the base backs off from the wall before driving, m; default "
        f"{T.BASE_CLEARANCE:g}", flag="--clearance", metavar="M", low=0.0, high=5.0)
    speed: float = option(
        T.DRAW_SPEED, "drawing speed along the path, m/s, for the time estimate (simulate draws at the plan's "
        f"speed unless told otherwise); default {T.DRAW_SPEED:g}", flag="--speed", metavar="M/S",
        low=0.0, low_open=True, high=0.5)
    model_error: float = option(
        T.MODEL_ERROR, "the wall may lie anywhere within ±M metres of its model along its normals: every pose, "
        f"approach and retreat is verified for it; default {T.MODEL_ERROR:g} (the paper's 5 cm); 0 = trust "
        "the model", flag="--model-error", metavar="M", low=0.0, high=0.5)
    min_model_error: float = option(
        T.MIN_MODEL_ERROR, "the floor of the margins, metres: a pose that no base reaches with the wall ±--model-error off "
        "gets the largest margin some base allows, down to this; below it cover refuses; default "
        f"{T.MIN_MODEL_ERROR:g} (a 2 cm error is what a single scan or a tape-measured model routinely has); "
        "capped at --model-error", flag="--min-model-error", metavar="M", low=0.0, high=0.5)
    pen_lift: float | None = option(
        None, "pen-up hop off the wall between runs, m (export and simulate use it); default --model-error + "
        "0.02", flag="--pen-lift", metavar="M", low=0.0, low_open=True, high=0.5)
    pen_change_time: float = option(
        T.PEN_CHANGE_TIME, "seconds an operator needs to change the pen, priced against base moves when choosing "
        "one visit per base (all its colours) or one pass per colour; default "
        f"{T.PEN_CHANGE_TIME:g}", flag="--pen-change-time", metavar="S", low=0.0, high=1e6)
    coverage: str = option(
        "3d", "coverage model: 3d (each wall point tested at its own height and distance against the arm's "
        "reach table) or slab (the paper's circle C on one height slab); default 3d", flag="--coverage",
        metavar="3d|slab", choices=("3d", "slab"))
    lift: tuple[float, float] | None = option(
        None, "a vertical lift under the arm with this travel, metres above the stock mount (0 = stock "
        "height), e.g. 0,1; cover picks its height per base pose (base_lift); 3d coverage only; default none",
        flag="--lift", metavar="ZMIN,ZMAX", parse=parse_pair("lift", "ZMIN,ZMAX"))
    shift: float | None = option(
        None, "split the plan into work sessions of at most this long, each ending at a base visit with the "
        "lift down and the pen capped (plan datasets visit_session, session_time), e.g. 8h, 90m, 1h30m or "
        "seconds; default one session", flag="--shift", metavar="DURATION", parse=parse_duration, low=60.0,
        high=1e7)
    pen_capacity: float | None = option(
        None, "metres of line one pen draws before it runs dry: pen swaps are scheduled between runs and timed "
        "like colour changes (--pen-change-time; plan attribute pen_swaps); default unlimited",
        flag="--pen-capacity", metavar="M", low=0.0, low_open=True, high=1e6)
    workers: int = option(
        T.COVER_WORKERS, "worker processes for the IK check of large drawings (from 20k poses), the coverage "
        f"matrix, the motion check and the travel heights; the plan does not depend on it; default {T.COVER_WORKERS}",
        flag="--workers", metavar="N", low=1, high=64)
    max_tilt: float = option(
        T.MAX_TILT_DEG, "the most a pen may be tilted from -normal, degrees: a pose no base holds at --model-error "
        "with the pen along -normal is tried with the pen tilted up, down and sideways in steps up to this, "
        f"the smallest tilt that holds the largest margin kept (plan dataset pose_axis); default {T.MAX_TILT_DEG:g} "
        "(the reach map's cone); 0 = never tilt", flag="--max-tilt", metavar="DEG", low=0.0, high=45.0)
    # the Python API's own knobs (no flag)
    facing_deg: float = option(
        T.FACING_DEG, "a wall point counts as covered only with the base heading within this angle of "
        "-normal, degrees", low=0.0, low_open=True, high=180.0)
    color_mode: str = option(
        "auto", "auto (the cheaper of base-major and colour-major), base-major or colour-major",
        choices=("auto", "base-major", "colour-major"))
    check_motion: bool = option(
        True, "check every pen-down run as a joint-space motion (with verify_ik): runs that jump or touch the "
        "wall are split")

    @property
    def hop(self) -> float:
        """The pen-up hop off the wall, m: ``pen_lift``, else ``model_error`` + MARGIN_CLEARANCE."""
        return self.model_error + T.MARGIN_CLEARANCE if self.pen_lift is None else self.pen_lift

    def check_together(self) -> None:
        from ..robot.lift import check_lift

        if self.hop > 0.5:
            raise UsageError(f"`pen_lift` must be a length in (0, 0.5] m, got {self.hop:g} (`model_error` + "
                             f"{T.MARGIN_CLEARANCE:g} m when not given)")

        if self.lift is not None:
            check_lift(self.lift)
            if self.coverage != "3d":
                raise UsageError("`lift` needs `coverage` 3d: the slab model has a single height band")
        if self.pen_lift is not None and self.pen_lift < self.model_error:
            raise UsageError(f"`pen_lift` {self.pen_lift:g} m is below `model_error` {self.model_error:g} m: a "
                             "wall that much closer would meet the pen between runs; use `pen_lift` "
                             f"{self.model_error + T.MARGIN_CLEARANCE:g}")
