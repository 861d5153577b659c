"""The behaviour figures of every summary (``Summary.behaviour``) against the run's own totals and
trace: shares that add up, a battery charge that accounts for the SOC, engine starts and gear
times as the trace shows them."""

from __future__ import annotations

import math

import numpy as np
import pytest

import hevsim
from hevsim.simulate import TOPOLOGIES
from hevsim.units import J_PER_KWH

SHARE_TOLERANCE = 1e-9


@pytest.fixture(scope="module", params=hevsim.list_vehicles())
def udds(request):
    """UDDS at 0.1 s: steps next to a change of gear are then a small share of the cycle."""
    vehicle = hevsim.load_vehicle(request.param)
    return vehicle, hevsim.simulate(vehicle, "udds", 0.1)


def test_shares_add_up_to_their_wholes(udds) -> None:
    _, result = udds
    s = result.summary
    b = s.behaviour
    assert sum(b.time_share.values()) == pytest.approx(1.0, abs=SHARE_TOLERANCE)
    assert sum(b.traction_share.values()) == pytest.approx(1.0, abs=SHARE_TOLERANCE)
    assert sum(b.braking_share.values()) == pytest.approx(1.0, abs=SHARE_TOLERANCE)
    assert sum(b.traction_in_mode_j.values()) == pytest.approx(s.wheel_energy_positive_j, rel=1e-9)
    assert sum(b.braking_in_mode_j.values()) == pytest.approx(s.wheel_energy_braking_j, rel=1e-9)
    for mode, seconds in s.time_in_mode_s.items():
        assert b.time_share[mode] == pytest.approx(seconds / s.duration_s, rel=1e-12, abs=1e-15)
    if b.gear_share:
        assert sum(b.gear_share.values()) == pytest.approx(1.0, abs=SHARE_TOLERANCE)


def test_battery_charge_accounts_for_the_soc_change(udds) -> None:
    """A·h out less A·h in times the coulombic efficiency is the charge the SOC lost. The power
    split's current nets a start's discharge against a charge in the same step, which its cells
    store apart: there the two agree to 1e-3 of the throughput."""
    vehicle, result = udds
    s, b = result.summary, result.summary.behaviour
    declaration = TOPOLOGIES[vehicle.kind].DECLARATION
    if math.isnan(s.soc_start):
        assert math.isnan(b.battery_out_kwh) and math.isnan(b.battery_in_kwh) and math.isnan(b.battery_out_ah)
        return
    assert b.battery_out_kwh * J_PER_KWH == pytest.approx(s.energy_consumed_j, rel=1e-12)
    assert (b.battery_out_kwh - b.battery_in_kwh) * J_PER_KWH == pytest.approx(
        s.battery_net_energy_j, rel=1e-9, abs=1e-6)
    P = declaration.P
    if "internal_resistance_battery" in declaration.parameters and vehicle.parameters[P.INTERNAL_RESISTANCE_BATTERY] <= 0:
        assert math.isnan(b.battery_out_ah) and math.isnan(b.battery_in_ah)  # constant efficiency: no current
        return
    capacity_ah = vehicle.parameters[P.BATTERY_CAPACITY_AH]
    efficiency = vehicle.parameters[P.BATTERY_COULOMBIC_EFFICIENCY]
    lost_ah = -(s.soc_end - s.soc_start) * capacity_ah
    tolerance = (1e-3 if vehicle.kind == "power_split" else 1e-9) * (b.battery_out_ah + b.battery_in_ah)
    assert b.battery_out_ah - efficiency * b.battery_in_ah == pytest.approx(lost_ah, abs=tolerance)


def test_gear_shares_are_the_traces_gear_histogram(udds) -> None:
    """The totals count each piece of a step in its own gear, the trace a step in its longest
    piece's: they can differ only on steps next to a change of gear."""
    _, result = udds
    b, trace, dt = result.summary.behaviour, result.trace, result.summary.dt_s
    if "gear" not in trace or not (trace["gear"] > 0).any():
        assert b.gear_share == {} and b.time_in_gear_s == {}
        return
    gears = trace["gear"].to_numpy()
    changed = np.flatnonzero(gears[1:] != gears[:-1])
    near_a_change = np.union1d(changed, changed + 1).size
    for gear, seconds in b.time_in_gear_s.items():
        assert seconds == pytest.approx(dt * np.count_nonzero(gears == int(gear)), abs=dt * near_a_change + 1e-9)
    assert near_a_change * dt < 0.02 * result.summary.duration_s  # the bound is a tight one


def test_engine_starts_are_the_traces_stopped_to_running_steps() -> None:
    result = hevsim.simulate("insight2000", "nycc")
    running = result.trace["engine_running"].to_numpy() > 0.5  # the state at the start of each step
    starts = int(np.count_nonzero(~running[:-1] & running[1:]))
    assert starts > 10
    assert result.summary.behaviour.engine_starts == starts


def test_pieces_of_a_run_add_up_to_the_whole() -> None:
    whole = hevsim.simulate("insight2000", "nycc", trace=False).summary.behaviour
    pieces = hevsim.simulate("insight2000", "nycc", trace_to=lambda piece: None).summary.behaviour
    assert pieces.engine_starts == whole.engine_starts
    assert pieces.battery_out_ah == pytest.approx(whole.battery_out_ah, rel=1e-12)
    for name in ("time_share", "traction_share", "braking_share", "gear_share"):
        assert getattr(pieces, name) == pytest.approx(getattr(whole, name), rel=1e-12, abs=1e-15)


def test_a_car_without_an_engine_has_no_starts_and_no_gears() -> None:
    b = hevsim.simulate("leaf2016", "nycc", trace=False).summary.behaviour
    assert b.engine_starts == 0 and b.gear_share == {} and b.time_in_gear_s == {}
