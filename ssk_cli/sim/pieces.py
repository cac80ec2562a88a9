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


@dataclass
class Piece:
    """Rows of ``sequence`` (drawing order) drawn from base pose ``base``; ``drive_from``: the
    base pose the piece starts at and drives from (None = it starts at ``base``)."""

    base: int
    rows: list
    drive_from: int | None = None


@dataclass
class Record:
    """What a piece (or a run) recorded. Times are from the piece's own start."""

    ink: list = field(default_factory=list)            # (x, y, z, force, time, run)
    trace: list = field(default_factory=list)          # (time, force, contact, run, s)
    pen_up_contact: float = 0.0                        # s the pen touched the wall pen-up
    sim_time: float = 0.0                              # s simulated
    steps: int = 0
    rows: list = field(default_factory=list)           # sequence rows drawn to the end

    def keep_rows(self, rows) -> "Record":
        """This record cut to the runs of ``rows`` (for a piece interrupted mid-run)."""
        rows = set(int(r) for r in rows)
        return Record(ink=[i for i in self.ink if int(i[5]) in rows], trace=[t for t in self.trace if int(t[3]) in rows],
                      pen_up_contact=self.pen_up_contact, sim_time=self.sim_time, steps=self.steps,
                      rows=[r for r in self.rows if r in rows])


def plan_pieces(sequence: np.ndarray, first_run: int = 0) -> list[Piece]:
    """The pieces drawing rows ``first_run`` .. R-1 of ``sequence`` (R, 4): consecutive rows of
    one base pose form a piece; a piece after another drives from that one's base pose."""
    pieces: list[Piece] = []
    for r in range(int(first_run), len(sequence)):
        j = int(sequence[r, 0])
        if pieces and pieces[-1].base == j:
            pieces[-1].rows.append(r)
        else:
            pieces.append(Piece(base=j, rows=[r], drive_from=pieces[-1].base if pieces else None))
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
        t0 += rec.sim_time
    out.sim_time = t0
    return out
