"""SOC stays in its window whatever the battery's size: the
schema refuses a capacity below 0.05 Ah (0.1 kWh for a BEV); every capacity it accepts, from
there up to the shipped one, and every start inside the window, must keep the SOC in [0, 1] and
inside the strategy's (a BEV's battery's) window."""

from __future__ import annotations

import numpy as np
import pytest

import hevsim
from hevsim.plots import soc_window

CAPACITY = {"thesis": "battery.capacity_ah", "insight2000": "battery.capacity_ah", "prius_jpn": "battery.capacity_ah",
            "leaf2016": "battery.capacity_kwh"}
SMALLEST = {"battery.capacity_ah": 0.05, "battery.capacity_kwh": 0.1}  # the schema's lower bounds
CYCLES = ("us06", "nycc")


def soc_extremes(vehicle: str, cycle: str) -> tuple[float, float, np.ndarray, np.ndarray]:
    """(window low, high, SOC minima, maxima) over capacities from the smallest allowed up to
    the shipped one, started at the shipped SOC and at both edges of the window."""
    loaded = hevsim.load_vehicle(vehicle)
    low, high = soc_window(loaded.spec)
    key = CAPACITY[vehicle]
    shipped = getattr(loaded.spec.battery, key.rpartition(".")[2])
    grid = hevsim.factorial({key: np.geomspace(SMALLEST[key], shipped, 4),
                             "battery.soc_initial": [low + 1e-6, loaded.spec.battery.soc_initial, high - 1e-6]})
    frame = hevsim.simulate_batch(vehicle, cycle, grid, progress=False)
    return low, high, frame["soc_min"].to_numpy(), frame["soc_max"].to_numpy()


@pytest.mark.parametrize("cycle", CYCLES)
@pytest.mark.parametrize("vehicle", sorted(CAPACITY))
def test_soc_never_leaves_zero_to_one(vehicle: str, cycle: str) -> None:
    _, _, minima, maxima = soc_extremes(vehicle, cycle)
    assert np.all(minima >= 0.0) and np.all(maxima <= 1.0), (minima.min(), maxima.max())


def test_soc_never_leaves_its_window() -> None:
    outside = []
    for vehicle in sorted(CAPACITY):
        for cycle in CYCLES:
            low, high, minima, maxima = soc_extremes(vehicle, cycle)
            if minima.min() < low - 1e-9 or maxima.max() > high + 1e-9:
                outside.append((vehicle, cycle, float(minima.min()), float(maxima.max()), low, high))
    assert not outside, outside


def test_a_window_narrower_than_the_machines_reach_is_kept() -> None:
    """prius_jpn with a 0.05 A·h pack and a final drive of 10 once fell to SOC -0.46 at 68 V (its
    floor 240 V) on UDDS: braking at the window's top, MG2 motored to take the generator's charge,
    and, its full torque overshooting the window's other edge, was left at it."""
    frame = hevsim.simulate_batch("prius_jpn", "udds", {"battery.capacity_ah": 0.05,
                                                        "planetary.final_drive_ratio": 10.0}, progress=False)
    low, high = soc_window(hevsim.load_vehicle("prius_jpn").spec)
    assert low - 1e-9 <= frame["soc_min"].iloc[0] and frame["soc_max"].iloc[0] <= high + 1e-9, frame.iloc[0]


@pytest.mark.parametrize("vehicle, floor", [("thesis", "control.soc_low"), ("advisor_small_series", "battery.soc_min"),
                                             ("leaf2016", "battery.soc_min")])
def test_a_floor_of_zero_is_never_crossed_by_round_off(vehicle: str, floor: str) -> None:
    """thesis from soc_low = soc_initial = 0 reached -1.0e-17 on UDDS: the current that takes a
    step to the floor came back through the terminal power's inverse a few ulps too large."""
    frame = hevsim.simulate_batch(vehicle, "udds", {floor: 0.0, "battery.soc_initial": 0.0}, progress=False)
    assert frame["soc_min"].iloc[0] >= 0.0, frame["soc_min"].iloc[0]


def test_a_bev_at_its_floor_stays_there() -> None:
    """leaf2016 from soc_min = soc_initial = 0 once reached -0.00028 on NYCC."""
    frame = hevsim.simulate_batch("leaf2016", "nycc", {"battery.soc_min": 0.0, "battery.soc_initial": 0.0},
                                  progress=False)
    assert frame["soc_min"].iloc[0] >= 0.0, frame["soc_min"].iloc[0]


@pytest.mark.parametrize("dt", [1.0, 0.5])
@pytest.mark.parametrize("cycle", ["udds", "nycc"])
def test_heavy_accessories_keep_the_floor(cycle: str, dt: float) -> None:
    """An IMA engine stopped near the floor is restarted before the accessories take the pack
    past it. Reckoned over a few-millisecond piece of a step, the reserve for that had shrunk to
    the cranking alone: 3 kW of accessories ended UDDS at SOC 0.19996 on the shipped pack and
    0.196 on a 0.05 A·h one, 1 kW on a 0.05 A·h pack NYCC at 0.197 (0.5 s)."""
    grid = hevsim.factorial({"accessory.electrical_load_w": [1000.0, 3000.0],
                             "battery.capacity_ah": [0.05, 0.3, 1.0, 6.0]})
    frame = hevsim.simulate_batch("insight2000", cycle, grid, dt, progress=False)
    low, _ = soc_window(hevsim.load_vehicle("insight2000").spec)
    assert frame["soc_min"].min() >= low - 1e-9, frame.loc[frame["soc_min"].idxmin()]
