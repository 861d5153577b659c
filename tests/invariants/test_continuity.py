"""A result moves smoothly with the vehicle's parameters: a gram more of the car does not turn one
of its launches into another kind of launch.

A 0.05 % heavier car burns some 0.02 % more fuel (its fuel's elasticity to mass is well below 1
on these cycles); a choice that jumps with the load, as a launch that slipped the clutch at one of
two engine speeds did, had put +0.8 % (the small conventional car, NYCC) and +1.3 % (insight2000,
US06) between two masses 0.5 kg apart. At the default 1 s step, masses 0.5 kg apart over 20 kg.
What is left is an upshift that comes in one step or the next (insight2000 on US06: up to +0.24 %),
and on insight2000's US06 a kick-down: at one mass second gear falls short of a step by a hair and
the driver kicks down to first, the engine at 543 rad/s instead of 274 for that second; a discrete
choice, not a launch rule. It jumps by up to 0.57 % (before the axle's drag: 994 to 997 kg, 1,017
kg; with it, inside the window: 984 and 986 kg).
"""

from __future__ import annotations

import numpy as np
import pytest

import hevsim

# The most the fuel of a car 0.5 kg heavier may differ by, as a share of it: five times the mass's share.
LARGEST_JUMP = 5 * 0.5 / 1000.0


KICKDOWN_TO_FIRST = ("with the axle's drag the kick-down to first of the docstring falls inside this window: "
                     "+0.49 % from 984 to 984.5 kg (at 15 s, 2.3 g) and +0.45 % from 986 to 986.5 kg (at 549 s)")


@pytest.mark.parametrize(("vehicle", "cycle", "around_kg"), [
    ("advisor_small_conventional", "nycc", 989.0), ("thesis", "nycc", 1500.0), ("insight2000", "udds", 1000.0),
    pytest.param("insight2000", "us06", 984.0, marks=pytest.mark.xfail(strict=True, reason=KICKDOWN_TO_FIRST))])
def test_fuel_moves_smoothly_with_the_mass(vehicle, cycle, around_kg):
    masses = around_kg + np.arange(-10.0, 10.5, 0.5)
    fuel = hevsim.simulate_batch(vehicle, cycle, {"chassis.mass_kg": masses}, 1.0, workers=1).fuel_g.to_numpy()
    assert (np.abs(np.diff(fuel)) / fuel[:-1] <= LARGEST_JUMP).all()
