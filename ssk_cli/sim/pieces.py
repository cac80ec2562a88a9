"""A plan's execution cut into independent pieces, and their records stitched back in order.

A piece is one base visit (the rows of ``sequence`` drawn from one base pose), or its part from
the row a run resumes at. It starts from the state the plan gives it: the arm tucked at the
previous visit's base pose, then the drive to its own (the first piece of a run starts tucked
at its own base pose). Its result depends on the piece alone, so pieces can run in any process
and in any order, and the stitched run is the same for any number of workers.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


#: m of planned pen-down path after which a base visit is cut into a further piece
PIECE_LENGTH = 1.0


@dataclass
class Piece:
    """Rows of ``sequence`` (drawing order) drawn from base pose ``base``. It starts tucked at
    base pose ``drive_from`` and drives to ``base``; or (``after`` set) at ``base`` with the pen
    where the run ``after`` (a row of the same visit) left it, backed off the wall; or (neither)
    tucked at ``base``."""

    base: int
    rows: list
    drive_from: int | None = None
    after: int | None = None


@dataclass
class Record:
    """What a piece (or a run) recorded. Times are from the piece's own start."""

    ink: list = field(default_factory=list)            # (x, y, z, force, time, run)
    trace: list = field(default_factory=list)          # (time, force, contact, run, s)
    pen_up_contact: float = 0.0                        # s the pen touched the wall pen-up
    sim_time: float = 0.0                              # s simulated
    steps: int = 0
    rows: list = field(default_factory=list)           # sequence rows drawn to the end
    force_peak: float = 0.0                            # N, the largest pen force at any step

    def keep_rows(self, rows) -> "Record":
        """This record cut to the runs of ``rows`` (for a piece interrupted mid-run)."""
        rows = set(int(r) for r in rows)
        return Record(ink=[i for i in self.ink if int(i[5]) in rows], trace=[t for t in self.trace if int(t[3]) in rows],
                      pen_up_contact=self.pen_up_contact, sim_time=self.sim_time, steps=self.steps,
                      rows=[r for r in self.rows if r in rows], force_peak=self.force_peak)


def plan_pieces(sequence: np.ndarray, first_run: int = 0, lengths=None, piece_length: float = PIECE_LENGTH) -> list[Piece]:
    """The pieces drawing rows ``first_run`` .. R-1 of ``sequence`` (R, 4): consecutive rows of
    one base pose form a visit, cut into pieces once a piece holds ``piece_length`` m of the
    planned run lengths ``lengths`` (R,) (None: visits are not cut). The cut depends on the
    plan alone, never on the number of workers."""
    pieces: list[Piece] = []
    held = 0.0
    for r in range(int(first_run), len(sequence)):
        j = int(sequence[r, 0])
        same_visit = r > 0 and int(sequence[r - 1, 0]) == j
        if pieces and pieces[-1].base == j and same_visit and (lengths is None or held < piece_length):
            pieces[-1].rows.append(r)
        elif same_visit:                                  # a cut inside a visit, or a resume mid-visit
            pieces.append(Piece(base=j, rows=[r], after=r - 1))
            held = 0.0
        else:
            pieces.append(Piece(base=j, rows=[r], drive_from=pieces[-1].base if pieces else None))
            held = 0.0
        held += 0.0 if lengths is None else float(lengths[r])
    return pieces


def stitch(records: list[Record]) -> Record:
    """One record of pieces executed one after the other: each piece's times shifted by the
    simulated time of the pieces before it."""
    out = Record()
    t0 = 0.0
    for rec in records:
        out.ink += [(x, y, z, f, t + t0, r) for x, y, z, f, t, r in rec.ink]
        out.trace += [(t + t0, f, c, r, s) for t, f, c, r, s in rec.trace]
        out.pen_up_contact += rec.pen_up_contact
        out.steps += rec.steps
        out.rows += list(rec.rows)
        out.force_peak = max(out.force_peak, rec.force_peak)
        t0 += rec.sim_time
    out.sim_time = t0
    return out
