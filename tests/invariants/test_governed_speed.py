"""No engine is driven past its governed speed: a gear that would take it there is shifted up
at the rev limit, the step cut where it is reached, and a car asking more than its top gear gives
falls behind at the governor rather than over-revving.

Measured before: insight2000 with a 4.5 final drive ended a step at 701.6 rad/s (its governed
speed 628.3) still giving 80 N·m; the small conventional car, 30 % lighter, at 622.6 (596.9) on
US06; and, on a 170 km/h motorway beyond its top speed, it hunted between 3rd and 4th every 2 s,
burning 2,390 g at 0.1 s against 2,096 g at 1 s."""

from __future__ import annotations

import numpy as np
import pytest

import hevsim
from hevsim import DriveCycle

ENGAGED = ("drive", "fuel_cut", "assist", "charge", "regen")


def ends_past_the_governor(vehicle: hevsim.Vehicle, cycle, dt: float) -> int:
    trace = hevsim.simulate(vehicle, cycle, dt).trace
    engaged = trace["mode"].isin(ENGAGED).to_numpy() & (trace.engine_torque_nm.to_numpy() > 0.0)
    governed = vehicle.spec.engine.max_speed_rad_s
    return int((engaged & (trace.engine_speed_end_rad_s.to_numpy() > governed * (1.0 + 1e-9))).sum())


@pytest.mark.parametrize("name", ["insight2000", "thesis", "advisor_small_conventional"])
@pytest.mark.parametrize("dt", [1.0, 0.1])
def test_no_step_ends_past_the_governed_speed_on_us06(name: str, dt: float) -> None:
    lighter = hevsim.variant(name, {"chassis.mass_kg": [0.7 * hevsim.load_vehicle(name).spec.chassis.mass_kg]}, 0)
    assert ends_past_the_governor(hevsim.load_vehicle(name), "us06", dt) == 0
    assert ends_past_the_governor(lighter, "us06", dt) == 0


def test_a_launch_beyond_the_car_reaches_the_governor_and_shifts_up() -> None:
    short_geared = hevsim.variant("insight2000", {"transmission.final_drive_ratio": [4.5]}, 0)
    time = np.arange(0.0, 41.0)
    steep = DriveCycle("too_steep", time, np.interp(time, [0, 5, 30, 40], [0, 30, 30, 0]))
    assert ends_past_the_governor(short_geared, steep, 1.0) == 0
    trace = hevsim.simulate(short_geared, steep, 1.0).trace
    assert trace.engine_speed_end_rad_s.max() <= short_geared.spec.engine.max_speed_rad_s * (1.0 + 1e-9)
    assert (trace.gear > 1).any()


def test_a_motorway_beyond_the_top_speed_neither_hunts_nor_depends_on_the_step() -> None:
    tall = hevsim.variant("advisor_small_conventional", {"transmission.final_drive_ratio": [0.8]}, 0)
    fuel, shifts = {}, {}
    for dt in (1.0, 0.1):
        time = np.arange(0.0, 720.0 + dt / 2, dt)
        motorway = DriveCycle("motorway_170", time, np.interp(time, [0, 60, 660, 720], [0, 47.22, 47.22, 0]))
        result = hevsim.simulate(tall, motorway, dt)
        assert not result.summary.trace_followed
        fuel[dt] = result.summary.fuel_g
        shifts[dt] = int((result.trace.shift_reason != "none").sum())
    assert fuel[1.0] == pytest.approx(fuel[0.1], rel=0.005)
    assert max(shifts.values()) <= 12  # up through the gears and back down once, not a shift every two seconds
