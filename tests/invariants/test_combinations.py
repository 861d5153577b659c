"""Every combination of power management and battery runs, and stays physical.

The choices are fields of the vehicle file, and any combination runs: here each of the
2 × 2 combinations is built from the shipped insight2000 file and driven over NYCC and HWFET.
(Every car follows the trace with the same driver, powertrains/loop.py: there is no driver to choose.)
"""

from __future__ import annotations

import itertools
import json

import pytest

import hevsim
from hevsim.vehicles.loader import SHIPPED

BATTERIES = {
    "constant_voltage": {"model": "constant_voltage", "voltage_v": 144.0, "capacity_ah": 6.5, "soc_initial": 0.6},
    "internal_resistance": None,  # the shipped insight2000 battery
}


def shipped(name: str) -> dict:
    return json.loads((SHIPPED / f"{name}.json").read_text())


def combination(tmp_path, strategy: str, battery: str):
    data = shipped("insight2000")
    data["control"] = shipped("thesis")["control"] if strategy == "thesis_rules" else data["control"]
    if BATTERIES[battery] is not None:
        data["battery"] = BATTERIES[battery]
    path = tmp_path / f"{strategy}-{battery}.json"
    path.write_text(json.dumps(data))
    return hevsim.load_vehicle(path)


@pytest.mark.parametrize("strategy, battery", list(itertools.product(("thesis_rules", "honda_ima"), BATTERIES)))
@pytest.mark.parametrize("cycle", ["nycc", "hwfet"])
def test_any_combination_runs_and_conserves_energy(tmp_path, strategy, battery, cycle):
    vehicle = combination(tmp_path, strategy, battery)
    s = hevsim.simulate(vehicle, cycle, 0.1, trace=False).summary
    assert abs(s.energy_balance_residual_j) <= 1e-3 * s.fuel_energy_j
    assert vehicle.spec.control.soc_low - 1e-3 <= s.soc_min <= s.soc_max <= vehicle.spec.control.soc_high + 1e-3
    assert s.energy_regen_braking_j <= s.wheel_energy_braking_j
    assert s.distance_m == pytest.approx(s.cycle_distance_m, rel=0.05)
