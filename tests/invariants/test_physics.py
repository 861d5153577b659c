"""Physical invariants on every shipped cycle for both shipped parameter sets."""

from __future__ import annotations

import math

import numpy as np
import pytest

import hevsim
from hevsim.powertrains.loop import gap_left
from hevsim.units import J_PER_KWH

from ..conftest import CYCLES, VEHICLES, summary
from .test_every_step import run as traced

# Backward-facing road-load energies of a 1000 kg Insight on the cycle's trace, and
# the fuel-economy ceiling at the engine's best efficiency (39.6 %) with no regeneration.
WHEEL_ENERGY_OUT_KWH_1000KG = {"nycc": 0.183, "udds": 0.838, "hwfet": 1.057, "wvu_5peak": 0.405}
MPG_CEILING = {"nycc": 86.0, "udds": 118.0, "hwfet": 129.0, "wvu_5peak": 192.0}
# One step of the largest battery power (10 kW for 0.1 s) moves the Insight's SOC by 3e-4.
SOC_STEP_TOLERANCE = 1e-3


def test_energy_balance_closes(run):
    """fuel + battery = wheels + every loss + ΔKE, within 0.1 % of the fuel energy."""
    assert abs(run.energy_balance_residual_j) <= 1e-3 * run.fuel_energy_j


def test_every_loss_is_a_loss(run):
    """Dissipation is never negative: no component creates energy."""
    losses = {name for name in run.energy_balance_j if name.endswith("_loss_j")}
    assert {"engine_loss_j", "motor_loss_j", "battery_loss_j", "clutch_loss_j", "gearbox_loss_j",
            "friction_brake_loss_j", "rolling_resistance_loss_j", "aerodynamic_drag_loss_j"} <= losses
    for name in sorted(losses):
        assert run.energy_balance_j[name] >= -1e-6, name


def test_distance_matches_cycle_when_followed(run):
    """Distance travelled = ∫v dt of the cycle within 1 % wherever the trace is followed."""
    if run.trace_followed:
        assert run.distance_m == pytest.approx(run.cycle_distance_m, rel=0.01)


def test_soc_stays_in_window(run):
    vehicle = hevsim.load_vehicle(run.vehicle_name)
    assert run.soc_min >= vehicle.spec.control.soc_low - SOC_STEP_TOLERANCE
    assert run.soc_max <= vehicle.spec.control.soc_high + SOC_STEP_TOLERANCE


def test_regeneration_never_exceeds_braking_energy(run):
    """Energy into the battery from braking ≤ energy removed at the wheels × best generator efficiency."""
    best_generator = hevsim.load_vehicle(run.vehicle_name).maps.motor_efficiency.max()
    assert run.energy_regen_braking_j <= run.wheel_energy_braking_j * best_generator


def test_battery_terminal_energy_adds_up(run):
    """consumed − regenerated − charged by the engine = net energy out of the terminals."""
    net = run.energy_consumed_j - run.energy_regen_braking_j - run.energy_charge_engine_j
    assert run.battery_net_energy_j == pytest.approx(net, rel=1e-9, abs=1e-6)


def test_mode_times_cover_the_cycle(run):
    assert sum(run.time_in_mode_s.values()) == pytest.approx(run.duration_s, rel=1e-9)


@pytest.mark.parametrize("cycle", sorted(WHEEL_ENERGY_OUT_KWH_1000KG))
def test_wheels_deliver_at_least_the_road_load(cycle):
    """Following the trace needs at least its backward-facing wheel energy (1000 kg)."""
    run = summary("insight2000", cycle)
    assert run.wheel_energy_positive_j / J_PER_KWH >= 0.99 * WHEEL_ENERGY_OUT_KWH_1000KG[cycle]


@pytest.mark.parametrize("vehicle", VEHICLES)
@pytest.mark.parametrize("cycle", sorted(MPG_CEILING))
def test_no_fuel_economy_beats_the_ceiling(vehicle, cycle):
    run = summary(vehicle, cycle)
    assert math.isfinite(run.mpg_us) and run.mpg_us <= MPG_CEILING[cycle]


@pytest.mark.parametrize("vehicle", VEHICLES)
@pytest.mark.parametrize("cycle", CYCLES)
def test_fuel_converges_with_time_step(vehicle, cycle):
    """Fuel at dt = 0.1 s agrees with dt = 0.02 s within 1 %."""
    coarse, fine = summary(vehicle, cycle, 0.1), summary(vehicle, cycle, 0.02)
    assert coarse.fuel_g == pytest.approx(fine.fuel_g, rel=0.01)


@pytest.mark.parametrize("vehicle", VEHICLES)
@pytest.mark.parametrize("cycle", CYCLES)
def test_car_leaves_the_band_only_where_a_named_limit_binds(vehicle, cycle):
    """Any miss is the vehicle's limit, never the driver's: every stretch of steps that end outside
    the EPA ±2 mph / ±1 s band begins at a step where a named limit binds, or while the driver
    closes a gap that a limit opened (every step since the last limit closing it, as below: the
    band's ±1 s can move past a car catching up); and at each step of it where none binds the
    driver closes the gap to the trace (by the share 1 − ``loop.gap_left(dt)`` of it, as the
    loop's driver does each step) instead of letting it grow."""
    from hevsim.simulate import prepared_cycle

    dt = 0.1
    result = traced(vehicle, cycle, dt)
    trace = result.trace
    prepared = prepared_cycle(hevsim.load_cycle(cycle), dt)
    speed = trace.speed_mps.to_numpy()
    end = np.append(speed[1:], speed[-1] + trace.acceleration_mps2.iloc[-1] * dt)  # each step's last speed
    outside = (end < prepared.band_low_mps[1:]) | (end > prepared.band_high_mps[1:])
    assert outside.sum() * dt == pytest.approx(result.summary.time_outside_epa_band_s, abs=1e-9)
    limited = trace.limit.astype(str).to_numpy() != "none"
    desired = trace.speed_desired_mps.to_numpy()
    gap_before = desired - speed
    gap_after = np.append(desired[1:], prepared.uniform.speed_mps[-1]) - end
    shrunk = np.abs(gap_after) <= np.abs(gap_before) * gap_left(dt) + 1e-6 * (1.0 + end)

    def opened_by_a_limit(k: int) -> bool:
        while k >= 0 and not limited[k]:
            if not shrunk[k]:
                return False
            k -= 1
        return k >= 0

    starts = np.flatnonzero(outside & ~np.append(False, outside[:-1]))
    assert [f"step {k} (t = {trace.time_s.iloc[k]:.6g} s)" for k in starts if not opened_by_a_limit(k)] == []
    closing = outside & ~limited
    assert [f"step {k} (t = {trace.time_s.iloc[k]:.6g} s): gap {gap_before[k]:.6g} -> {gap_after[k]:.6g} m/s"
            for k in np.flatnonzero(closing & ~shrunk)] == []


@pytest.mark.parametrize("vehicle", VEHICLES)
def test_the_traced_and_untraced_loops_agree(vehicle):
    """The loop is compiled twice, with and without its trace: both give the same summary, to the bit."""
    for cycle in ("udds", "wvu_5peak"):
        traced = hevsim.simulate(vehicle, cycle, 0.1, trace=True).summary.to_dict()
        untraced = summary(vehicle, cycle).to_dict()
        for name, value in traced.items():
            assert value == untraced[name] or math.isnan(value) and math.isnan(untraced[name]), name
