"""Inputs the shipped cycles do not give: a car parked on a steep grade, uphill or downhill."""

from __future__ import annotations

import numpy as np
import pytest

import hevsim
from hevsim import DriveCycle
from hevsim.components import vehicle as chassis


@pytest.mark.parametrize("name", ["leaf2016", "insight2000"])
@pytest.mark.parametrize("grade", [0.15, -0.15])
def test_the_brakes_hold_a_parked_car_on_either_grade(name: str, grade: float) -> None:
    """Parked on a grade the brakes carry M·g·sin θ, whichever way it pulls: facing downhill the
    trace had read 0 N (the Insight on a 15 % descent needs 1,455 N)."""
    car = hevsim.load_vehicle(name)
    trace = hevsim.simulate(car, DriveCycle("parked", np.array([0.0, 60.0]), np.zeros(2), np.full(2, grade)),
                            1.0).trace
    mass, gravity = car.parameters[0], car.parameters[1]
    np.testing.assert_allclose(trace.friction_brake_force_n, abs(chassis.grade_force(mass, gravity, grade)),
                               rtol=1e-12)
    assert (trace.friction_brake_loss_w == 0.0).all() and (trace.speed_mps == 0.0).all()
