"""Inputs the shipped cycles do not give: a stop far harder than any driver's, within one step,
and a car parked on a steep grade, uphill or downhill."""

from __future__ import annotations

import numpy as np
import pytest

import hevsim
from hevsim import DriveCycle
from hevsim.components import vehicle as chassis

from .test_every_step import step_balance_residual

CRANKED = ("advisor_small_conventional", "insight2000")


def hard_stop(speed_mps: float, within_s: float) -> DriveCycle:
    """40 s up to ``speed_mps``, to rest within ``within_s``, 20 s parked."""
    return DriveCycle("hard_stop", np.array([0.0, 40.0, 40.0 + within_s, 60.0 + within_s]),
                      np.array([0.0, speed_mps, 0.0, 0.0]))


def below_idle_running(trace, idle_rad_s: float) -> list[str]:
    """Steps that begin with the engine running below its idle speed (a stall)."""
    speed = trace.engine_speed_before_rad_s.to_numpy()
    running = trace.engine_running.to_numpy() > 0.5 if "engine_running" in trace else np.ones(speed.size, bool)
    bad = np.flatnonzero(running & (speed < idle_rad_s * (1.0 - 1e-9)))
    return [f"step {k} (t = {trace.time_s.iloc[k]:g} s): engine at {speed[k]:.6g} rad/s" for k in bad[:5]]


@pytest.mark.filterwarnings("ignore::hevsim.OffSampleStepWarning")  # 0.5 s to rest: a 1 s step cuts across it
@pytest.mark.parametrize("name", CRANKED)
@pytest.mark.parametrize("dt", [1.0, 0.5])
@pytest.mark.parametrize("speed_mps, within_s", [(15.0, 1.0), (30.0, 2.0), (40.0, 0.5)])
def test_a_hard_stop_declutches_before_the_engine_stalls(name: str, dt: float, speed_mps: float,
                                                         within_s: float) -> None:
    """The clutch opens where the gearbox input falls to idle, however many gears the step passes
    on the way. With four pieces a step, the last one engaged at its mean speed, the small
    conventional car's engine had been dragged to rest braking from 15 m/s in 1 s at 1 s, and
    restarted the next step with no starter (417 J from nowhere); at 0.5 s, to 75 rad/s from
    30 m/s in 2 s; from 40 m/s in 0.5 s, to 2e-9 rad/s at either step (its idle: 83.8 rad/s)."""
    car = hevsim.load_vehicle(name)
    trace = hevsim.simulate(car, hard_stop(speed_mps, within_s), dt).trace
    assert below_idle_running(trace, car.spec.engine.idle_speed_rad_s) == []
    assert step_balance_residual(trace) == []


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
