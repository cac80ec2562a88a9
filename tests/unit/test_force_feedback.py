"""Force tracking on top of impedance: the force stays at its target whatever the model error."""

import pytest

from ssk_cli.sim.experiments import surface_deviation_experiment

#: pybullet runs of whole plans: tens of seconds each; make check leaves this module out
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def runs():
    # a wall 5 cm off its flat model; a small grid so the run stays short
    common = dict(amplitude=0.05, seed=3, cells=2, width=0.12, speed=0.08)
    return {ff: surface_deviation_experiment(force_feedback=ff, **common) for ff in (True, False)}


def test_force_tracking_holds_the_target_under_model_error(runs):
    tracked = runs[True]
    assert tracked.force_feedback
    assert tracked.contact_ratio > 0.99
    assert abs(tracked.force_mean - 2.5) < 0.25
    assert tracked.force_std < 0.6
    assert tracked.force_max < 12.0


def test_pure_impedance_force_follows_the_model_error(runs):
    # Eq. 7 alone: F = k_z (gamma_z + deviation), so the force wanders with the wall; tracking
    # removes most of that wander
    pure, tracked = runs[False], runs[True]
    assert not pure.force_feedback
    assert abs(pure.force_mean - 2.5) + pure.force_std > abs(tracked.force_mean - 2.5) + tracked.force_std
