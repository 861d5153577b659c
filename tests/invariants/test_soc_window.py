"""The SOC window holds whatever the pack's size: no step integrates past it.

A pack a hundredth of the real one empties or fills within a few steps, so the battery's limits
within a step (``battery.soc_window_power_limits``: no more current than takes SOC to an edge
within the step) are what keep it in; at the floor the accessories get only what the window
leaves. Tolerance 1e-3 of SOC, the slack the shipped-vehicle invariants allow.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import hevsim
from hevsim.components import battery

SLACK = 1e-3
SMALL_PACKS = {"insight2000": ("battery.capacity_ah", 0.05),   # 1/130 of the real 6.5 A·h
               "leaf2016": ("battery.capacity_kwh", 0.11)}     # 1/270 of the real 30 kWh


def window(vehicle: hevsim.Vehicle) -> tuple[float, float]:
    spec = vehicle.spec
    if hasattr(spec, "control") and hasattr(spec.control, "soc_low"):
        return spec.control.soc_low, spec.control.soc_high
    return spec.battery.soc_min, spec.battery.soc_max


@pytest.mark.parametrize("dt", [1.0, 0.1])
@pytest.mark.parametrize("cycle", ["udds", "us06"])
@pytest.mark.parametrize("name", sorted(SMALL_PACKS))
def test_a_tiny_pack_stays_in_its_window(name: str, cycle: str, dt: float) -> None:
    path, value = SMALL_PACKS[name]
    vehicle = hevsim.variant(name, {path: [value]}, 0)
    s = hevsim.simulate(vehicle, cycle, dt, trace=False).summary
    low, high = window(vehicle)
    assert low - SLACK <= s.soc_min <= s.soc_max <= high + SLACK
    assert abs(s.energy_balance_residual_j) <= 1e-9 * s.energy_throughput_j


def test_the_window_limits_move_soc_exactly_to_its_edges() -> None:
    """R = 0: P = Voc·I, I = ΔSOC·3600·Q/dt (÷ η charging), so a step at either limit ends on the edge."""
    q_ah, dt, voc, eta = 6.5, 0.5, 144.0, 0.9
    out_w, in_w = battery.soc_window_power_limits(0.3, 0.2, 0.8, q_ah, eta, voc, 0.0, 0.0, dt)
    assert 0.3 + battery.soc_rate(out_w / voc, q_ah, eta) * dt == pytest.approx(0.2, abs=1e-12)
    assert 0.3 + battery.soc_rate(-in_w / voc, q_ah, eta) * dt == pytest.approx(0.8, abs=1e-12)


def test_no_discharge_at_the_floor_and_no_charge_at_the_ceiling() -> None:
    assert battery.soc_window_power_limits(0.2, 0.2, 0.8, 6.5, 0.9, 144.0, 0.1, 0.1, 1.0)[0] == 0.0
    assert battery.soc_window_power_limits(0.8, 0.2, 0.8, 6.5, 0.9, 144.0, 0.1, 0.1, 1.0)[1] == 0.0


def test_a_current_beyond_matched_load_leaves_the_voltage_limit_to_bind() -> None:
    """Discharging, (Voc − R·I)·I falls beyond I = Voc/2R: the window then does not bind."""
    assert math.isinf(battery.soc_window_power_limits(0.9, 0.2, 0.95, 6.5, 0.9, 144.0, 1.0, 1.0, 1e-3)[0])


@pytest.mark.parametrize("vehicle", ["thesis", "insight2000"])
def test_at_its_floor_the_engine_carries_the_accessories(vehicle: str) -> None:
    """3 kW of accessories on a 1 A·h pack, most of UDDS at the floor. The machine's charge for
    them had been given back whenever the car braked lightly (rather than fire the engine) and
    cut to none where the battery still fell a few watts short: the thesis set served 1.1 of the
    4.1 MJ they asked, and more load burnt less fuel. Now 4.085 MJ; what is still short is where
    the engine is at full load, and the machine's efficiency guessed for the torque it ends at."""
    loads = (1000.0, 2000.0, 3000.0)
    frame = hevsim.simulate_batch(vehicle, "udds", {"accessory.electrical_load_w": loads,
                                                    "battery.capacity_ah": [1.0] * 3}, progress=False)
    asked = np.array(loads) * frame["duration_s"].to_numpy()
    served = frame["energy_balance_j.accessory_j"].to_numpy()  # all they drew, the battery's share or not
    assert np.all(served >= 0.99 * asked), served / asked
    assert np.all(np.diff(frame["fuel_g"].to_numpy()) > 0.0), frame["fuel_g"].tolist()
