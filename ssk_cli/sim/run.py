"""``simulate``: execute a coverage plan in pybullet and return the ink and its metrics as a Run.

The orchestration: the options and the plan checked, the wall to draw on (the model, a
perturbed or a true one), each base visit's true and believed pose (:mod:`.visits`), the plan
cut into pieces (:mod:`.pieces`) drawn in worker processes (:mod:`.parallel`), each by an
:class:`~ssk_cli.sim.execution.Execution` in a world of its own, and the pieces' records
stitched into the Run (:mod:`.metrics`, :mod:`.seams`).
"""

from __future__ import annotations

import time

import numpy as np

from .. import artifacts as A
from ..errors import ReachError, UsageError
from ..robot.bullet import wall_near
from .execution import Execution, execution_motion
from .options import SimOptions

WALL_MARGIN = 0.3          # m of wall kept around the drawing in the simulation
AXIAL_DAMPING = 60.0       # N s/m along the pen: damps the pen-on-wall contact mode


def check_plan(plan: A.Plan) -> None:
    """Refuse plans with nothing to draw or of the wrong shape (UsageError / EmptyInputError)."""
    from ..errors import EmptyInputError

    if len(plan.base_pose) == 0 or len(plan.sequence) == 0 or len(plan.poses.position) == 0:
        raise EmptyInputError("the plan has no pen-down runs (no base poses or an empty sequence); "
                              "make it with 'ssk cover' from non-empty poses")
    unassigned = int(np.count_nonzero(plan.point_base < 0))
    if unassigned and getattr(plan, "session", -1) >= 0:      # one session of a plan: its own runs only
        return
    if unassigned:
        raise UsageError(f"the plan is incomplete: {unassigned} of {len(plan.point_base)} poses have no base pose "
                         f"(point_base = -1); re-plan with 'ssk cover'")
    drawn = np.zeros(len(plan.point_base), dtype=bool)
    for _, first, last, _ in plan.sequence:
        drawn[first:last + 1] = True
    if not drawn.all():
        raise UsageError(f"the plan is incomplete: {int((~drawn).sum())} poses are in no pen-down run of "
                         f"'sequence'; re-plan with 'ssk cover'")


def unreachable_poses(plan: A.Plan, urdf: str | None = None) -> dict[int, np.ndarray]:
    """For each base pose j that draws: the pose indices (sorted) of its runs that the robot
    cannot reach from it. The judge is :func:`ssk_cli.robot.ik.solve_pen_poses`, the IK that
    ``cover`` verifies with, called as cover calls it (pen along −normal or the plan's tilted
    ``pose_axis``, the plan's seed, the
    reach map's robot, the tolerances of :mod:`ssk_cli.tolerances`), so both agree."""
    from ..robot import ik, lift

    options = ik.robot_of_reach(plan.reach)
    if urdf is not None:
        options.update(urdf=urdf, pen_length=None)
    out = {}
    for j, base in enumerate(plan.base_pose):
        rows = plan.runs_of_base(j)
        if not len(rows):
            continue
        idx = np.unique(np.concatenate([plan.run_points(r) for r in rows]))
        raised = (*base, 0.0 if plan.base_lift is None else float(plan.base_lift[j]))
        res = lift.solve_lifted(raised, plan.poses.position[idx], plan.pen_axes()[idx], seed=plan.seed,
                                **options)
        out[j] = idx[~np.asarray(res.ok, dtype=bool)]
    return out


def check_reach(plan: A.Plan, urdf: str | None = None) -> None:
    """Raise ReachError naming the first base pose with poses out of reach (see :func:`unreachable_poses`)."""
    for j, bad in unreachable_poses(plan, urdf).items():
        if bad.size:
            base = plan.base_pose[j]
            total = int((plan.point_base == j).sum())
            raise ReachError(f"the robot cannot reach {bad.size} of {total} poses from base pose {j} "
                             f"(x={base[0]:.3f}, y={base[1]:.3f}, yaw={base[2]:.3f}), first pose {bad[0]}; "
                             "re-plan with 'ssk cover' using this robot's reach map")


def _warn_tuck(plan: A.Plan, wall: A.Surface, urdf, tip) -> None:
    """Warn when the robot's tuck posture puts the pen less than the pen lift in front of the wall
    at some base visit (:func:`~.execution.tuck_clearance`): the moves out of it drag the pen
    through the wall (a public arm's cell without a tuck, whose rest posture reaches forward)."""
    from .execution import STANDOFF, tuck_clearance

    clear, j = tuck_clearance(plan, wall.vertices, wall.faces, wall.vertex_normals, urdf=urdf, tip=tip)
    if clear < STANDOFF:
        import warnings

        from ..errors import SskWarning

        where = f"{-1000 * clear:.0f} mm behind" if clear < 0 else f"only {1000 * clear:.0f} mm in front of"
        warnings.warn(f"with the arm tucked the pen tip is {where} the wall at base visit {j}: moves out of the "
                      "tuck drag the pen across it; give the robot cell an [arm] tuck posture that folds the arm "
                      "over its base", SskWarning)


def simulate(plan: A.Plan, options: SimOptions | None = None, *, true_surface: A.Surface | None = None, seed: int = 0,
             progress=None, urdf: str | None = None, gains: dict | None = None, sensor=None, **overrides) -> A.Run:
    """Draw ``plan`` in pybullet and return the ink and its metrics as a Run.

    options : :class:`~ssk_cli.sim.options.SimOptions` (default: its defaults), every knob's
    meaning, unit and default declared there (controller, force N, speed m/s — default the plan's
    drawing speed —, offset γz m, perturb m, base_error (σ_xy m, σ_yaw deg), localize, sensor_pose,
    rate Hz, from_run, workers, verify_ik, clearance m); ``overrides`` replace single fields of it
    (``simulate(plan, perturb=0.01)``). The inputs beside the options: true_surface : the wall to
    draw on instead of the model (not with ``perturb``); seed : the RNG seed of the perturbation
    and the base errors; progress : callable(fraction) or None; urdf : the robot to draw with
    (default: the plan's; its lift URDF for a plan with ``base_lift``); gains : overrides of
    :class:`ImpedanceGains` fields; sensor : the :class:`~ssk_cli.sim.scan.Sensor` to localise
    with (``sensor_pose`` replaces its mount). The run does not depend on ``workers``. Ctrl-C
    raises :class:`SimulationInterrupted` holding the run of the rows drawn before it.
    """
    from . import metrics as MX
    from .impedance import ImpedanceGains
    from .pieces import plan_pieces

    o = SimOptions.of(options, **overrides)
    if o.session is not None:                  # one work session of the plan (plan.sessions)
        from ..plan.sessions import session_plan

        plan = session_plan(plan, o.session).validate()
    if o.perturb > 0 and true_surface is not None:
        raise UsageError("give either `perturb` or `true_surface`, not both")
    check_plan(plan)
    if not o.from_run < len(plan.sequence):
        raise UsageError(f"`from_run` must be a row of the plan's sequence, 0..{len(plan.sequence) - 1}, "
                         f"got {o.from_run}")
    speed = o.draw_speed(plan)
    wall, deviation = _wall_to_draw(plan, true_surface, o.perturb, seed)
    near = wall_near(wall, plan.poses.position, WALL_MARGIN)  # what pybullet needs (and can hold)
    visits = _visits(plan, wall, o.base_error, o.localize, seed, o.sensor(sensor), o.repark_error)

    from ..robot import ik as _ik

    recorded = _ik.robot_of_reach(plan.reach)              # the robot the plan was made for
    tip = recorded["tip"] if urdf is None else None
    _warn_tuck(plan, wall, recorded["urdf"] if urdf is None else urdf, tip)
    if plan.base_lift is not None:                         # the arm on its lift (robot.lift)
        from ..robot.lift import lifted_robot

        urdf = lifted_robot((plan.lift_min, plan.lift_max), urdf if urdf is not None else recorded["urdf"],
                            recorded["pen_length"] if urdf is None else None, tip)
    elif urdf is None:
        urdf = recorded["urdf"]
    if o.verify_ik:
        check_reach(plan, urdf)
    mot = execution_motion(plan, speed=speed, offset=o.offset, clearance=o.clearance, deviation=deviation)
    impedance = ImpedanceGains(**{"k_axial": o.force / o.offset, "d_axial": AXIAL_DAMPING, **(gains or {})})
    lengths = MX.run_lengths(plan)
    pieces = plan_pieces(plan.sequence, o.from_run, lengths)
    config = dict(wall=(near.vertices, near.faces, near.vertex_normals), rate=o.rate, gui=o.gui, urdf=urdf, tip=tip,
                  options=dict(controller=o.controller, force=o.force, speed=speed, offset=o.offset, motion=mot,
                               gains=impedance, force_feedback=o.force_feedback, visits=visits))
    started = time.perf_counter()
    rec, interrupted = _draw_pieces(plan, pieces, config, lengths, o.from_run, o.workers, progress, o.cluster)
    wall_time = time.perf_counter() - started
    if rec.pen_up_contact > 0:
        import warnings

        from ..errors import SskWarning

        warnings.warn(f"the pen touched the wall during {rec.pen_up_contact:.2f} s of pen-up moves "
                      "(no ink recorded there); raise the clearance or re-plan the strokes' order", SskWarning)
    run = MX.make_run(plan, rec.ink, rec.trace, wall_vertices=wall.vertices, wall_faces=wall.faces,
                      sim_time=rec.sim_time, wall_time=wall_time, steps=rec.steps, deviation=deviation,
                      controller=o.controller, seed=seed, force_target=o.force, offset=o.offset,
                      pen_up_contact_time=rec.pen_up_contact,
                      force_feedback=o.force_feedback and o.controller == "impedance",
                      rows=rec.rows, first_run=o.from_run, complete=interrupted is None, force_peak=rec.force_peak)
    run = _with_seams(run, plan, visits, o.base_error, o.localize)
    if interrupted is not None:
        raise SimulationInterrupted(run, interrupted)
    return run


def _wall_to_draw(plan: A.Plan, true_surface: A.Surface | None, perturb: float, seed: int):
    """(the wall the pen meets, its largest deviation from the plan's model, m): ``true_surface``
    oriented like the model, else the model perturbed by ``perturb`` m (seeded), else the model."""
    from .perturb import orient_like, perturb_surface, surface_deviation

    model = plan.poses.surface
    if true_surface is not None:
        if len(true_surface.faces) == 0:
            raise UsageError("the true surface has no faces; give a mesh or a scan with enough points")
        wall = orient_like(model, true_surface)
    elif perturb > 0:
        wall = perturb_surface(model, perturb, seed=seed)
    else:
        wall = model
    return wall, (0.0 if wall is model else surface_deviation(model, wall.vertices, wall.faces))


def _draw_pieces(plan: A.Plan, pieces, config: dict, lengths, from_run: int, workers: int, progress, cluster=None):
    """The pieces drawn in ``workers`` processes, or on the Dask cluster ``cluster`` (an address
    or a ``distributed.Client``, :mod:`.cluster`: the same records), and their records stitched:
    (Record, the signal that interrupted them or None). ``progress(fraction)`` of the pen-down
    path from ``from_run`` (on a cluster: of the pieces finished)."""
    from .parallel import Interrupted, run_ordered
    from .pieces import stitch

    tick = None
    if progress is not None:
        total = max(sum(lengths[r] for r in range(from_run, len(lengths))), 1e-9)
        done = [0.0]

        def tick(metres):
            done[0] += metres
            progress(min(1.0, done[0] / total))

    jobs = [(plan, piece, config, tick if workers == 1 else None) for piece in pieces]
    interrupted = None
    try:
        if cluster is not None:
            from .cluster import run_on_cluster

            records = run_on_cluster(_run_shared, (plan, config), pieces, cluster,
                                     None if progress is None else (lambda k: progress(k / len(pieces))))
        else:
            records = run_ordered(_run_piece, jobs, workers,
                                  None if tick is None or workers == 1 else
                                  (lambda k: tick(sum(lengths[r] for r in pieces[k - 1].rows))))
    except Interrupted as exc:
        records = list(exc.done) + ([exc.partial] if exc.partial is not None else [])
        interrupted = exc.signum
    return stitch(records), interrupted


def _run_piece(job):
    """Execute one piece in a world of its own (a worker process calls this): its Record."""
    from .world import create_world

    plan, piece, config, tick = job
    world = create_world(*config["wall"], rate=config["rate"], gui=config["gui"], urdf=config["urdf"],
                         tip=config.get("tip"))
    try:
        return Execution(world, plan, progress=tick, **config["options"]).run_piece(piece)
    finally:
        world.close()


def _run_shared(shared, piece):
    """:func:`_run_piece` of ``piece`` with the ``(plan, config)`` every piece shares (a cluster task)."""
    plan, config = shared
    return _run_piece((plan, piece, config, None))


class SimulationInterrupted(Exception):
    """Ctrl-C or SIGTERM stopped ``simulate``: ``run`` holds the runs drawn before it
    (``complete`` False, ``next_run`` the sequence row to resume from) and ``signum`` the signal."""

    def __init__(self, run: A.Run, signum: int):
        super().__init__(f"interrupted; resume with --from-run {run.next_run}")
        self.run = run
        self.signum = signum


def _visits(plan: A.Plan, wall: A.Surface, base_error, localize: bool, seed: int, sensor, repark_error=(0.0, 0.0)):
    """Each base visit's true and believed pose (:func:`ssk_cli.sim.visits.plan_visits`); the
    visits that open a session after a shift boundary (:func:`~ssk_cli.sim.visits.resumed_visits`)
    re-parked ``repark_error`` (σ_xy m, σ_yaw deg) off their plan and re-localised."""
    import warnings

    from ..errors import SskWarning
    from .visits import plan_visits, resumed_visits

    return plan_visits(plan, wall, base_error=tuple(base_error), localize=localize, seed=seed, sensor=sensor,
                       warn=lambda m: warnings.warn(m, SskWarning), resumed=resumed_visits(plan),
                       repark_error=tuple(repark_error))


def _with_seams(run: A.Run, plan: A.Plan, visits, base_error, localize: bool) -> A.Run:
    """The run with its seam errors and each visit's base poses and registration."""
    from .seams import seam_errors

    err = seam_errors(plan, run.ink, run.ink_point)
    run.seam_errors = err
    run.seam_error_max = float(np.nanmax(err)) if np.isfinite(err).any() else (float("nan") if err.size else 0.0)
    run.base_true, run.base_believed = visits.true, visits.believed
    run.base_registered = visits.registered
    run.base_error_xy, run.base_error_yaw = float(base_error[0]), float(base_error[1])
    run.localized = bool(localize)
    done = [r for r in visits.results if r is not None]
    if done:
        run.localize_residual_max = max(r.residual_rms for r in done)
        run.localize_time_max = max(r.time for r in done)
        run.localize_unconstrained = sum(int(not r.constrained.all()) for r in done)
    return run
