"""Re-localising the base against the wall model: a simulated depth scan and its registration.

A base stops a few centimetres and a degree or two from where it was sent. A scanner on the
robot sees the wall; registering that scan to the wall model gives the base's true pose, from
which each visit's arm targets are re-expressed. Three rooms, re-exported here so that
``from ssk_cli.sim import localize as L`` keeps every public name:

- :mod:`.scan` — the scanner (:class:`Sensor`, :class:`Scanner`, :func:`ray_directions`, the
  frames :func:`pose_matrix` and :func:`base_matrix`);
- :mod:`.registration` — point-to-plane ICP in (x, y, yaw) against :class:`WallModel`, its
  observability, the ambiguity check and the edge brackets (:func:`register`,
  :func:`localize_scan` for ``ssk localize``);
- :mod:`.visits` — the visits of ``simulate``: odometry errors (:func:`draw_base_errors`), the
  re-registered poses (:func:`plan_visits` → :class:`Visits`), the targets' correction.
"""

from __future__ import annotations

from .registration import Localization, WallModel, localize_scan, register
from .scan import Scanner, Sensor, base_matrix, pose_matrix, ray_directions, wall_in_range
from .visits import Visits, correction, draw_base_errors, move_poses, plan_visits

__all__ = ["Localization", "Scanner", "Sensor", "Visits", "WallModel", "base_matrix", "correction",
           "draw_base_errors", "localize_scan", "move_poses", "plan_visits", "pose_matrix", "ray_directions",
           "register", "wall_in_range"]
