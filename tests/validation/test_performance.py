"""Full-throttle performance (``hevsim.performance``) against published road tests, and the
physics every full-throttle run must obey.

Published figures (``performance.PUBLISHED``, with their sources): the 2000 Insight's 0-100 km/h
"just under 11 seconds" (Canadian Auto Press, 2001), read as 10.9 s; the 2016 Leaf 30 kWh's
0-60 mph 10 s (FASTSim's vehicle database; a road test of the 2016 car gives 10.4 s). Tolerance
10 % each, the road test's own spread (drivers, load, weather) being of that order.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pandas as pd
import pytest

import hevsim
from hevsim import performance as perf
from hevsim.powertrains import crank, ima_hybrid
from hevsim.units import MPS_PER_KMH, RAD_S_PER_RPM

TOLERANCE = 0.10
SHIPPED = tuple(hevsim.list_vehicles())


@functools.cache
def figures(vehicle: str, dt: float | None = None) -> perf.Performance:
    return perf.performance(vehicle, dt)


@functools.cache
def launch(vehicle: str) -> pd.DataFrame:
    return perf.full_throttle(hevsim.load_vehicle(vehicle), 0.0, perf.REST_S, perf.SPRINT_S, perf.PERFORMANCE_STEP_S)


def published(vehicle: str, field: str) -> dict:
    label = perf.FIGURES[field][0]
    return next(row for row in figures(vehicle).published if row["figure"] == label)


def test_insight_zero_to_100_within_10_percent_of_the_road_test() -> None:
    """11.6 s at the tested car's mass, 931 kg (the road test's 856 kg plus a 75 kg driver),
    against "just under 11 seconds"; at the EPA test mass (1,000 kg) 12.4 s."""
    row = published("insight2000", "zero_to_100_kmh_s")
    assert row["mass_kg"] == pytest.approx(931.0)
    assert row["model_s"] == pytest.approx(row["published_s"], rel=TOLERANCE)


def test_a_road_test_at_another_mass_is_run_at_that_mass() -> None:
    """The heaviest plausible Insight is the file's own 1,000 kg: that end of the range is the
    file's figure, from a run of its own; lighter is faster."""
    row, own = published("insight2000", "zero_to_100_kmh_s"), figures("insight2000").zero_to_100_kmh_s
    assert perf.PUBLISHED["insight2000"]["zero_to_100_kmh_s"].mass_kg[2] == hevsim.load_vehicle(
        "insight2000").spec.chassis.mass_kg
    assert 100.0 * (own / row["published_s"] - 1.0) == pytest.approx(row["error_percent_heaviest"], abs=1e-9)
    assert row["error_percent_lightest"] < row["error_percent"] < row["error_percent_heaviest"]


def test_leaf_zero_to_60_within_10_percent_of_the_published_figure() -> None:
    """10.2 s against 10 s (a road test of the 2016 car: 10.4 s). Without its machine's 187 lb-ft
    torque limit (FASTSim's record has none: full power from standstill) it was 8.4 s, −16 %."""
    row = published("leaf2016", "zero_to_60_mph_s")
    assert row["model_s"] == figures("leaf2016").zero_to_60_mph_s  # at the file's mass: the database names no other
    assert row["model_s"] == pytest.approx(row["published_s"], rel=TOLERANCE)


def test_the_leafs_launch_is_held_to_its_machines_torque() -> None:
    """Below its base speed (80 kW / 253.5 N·m = 316 rad/s, 46.6 km/h through the 8.19 reduction
    on 0.336 m wheels) the machine gives its torque limit, no more, and the trace names that
    limit; above, its power."""
    spec = hevsim.load_vehicle("leaf2016").spec
    machine = spec.machine
    base_mps = machine.max_power_w / machine.max_torque_nm / spec.reduction.ratio * spec.chassis.wheel_radius_m
    trace = launch("leaf2016")
    torque = trace["machine_torque_nm"].to_numpy()
    assert torque.max() == pytest.approx(spec.machine.max_torque_nm, rel=1e-9)
    held = trace[np.isclose(torque, spec.machine.max_torque_nm, rtol=1e-9)]
    assert (held["limit"].astype(str) == "machine_torque").all()
    assert 0.9 * base_mps < held["speed_mps"].max() < base_mps


def test_a_full_throttle_launch_slips_the_clutch_at_the_engines_peak_torque() -> None:
    """FC_INSIGHT's full-load curve peaks at 4,582 rpm (90.8 N·m): a driver flooring it holds the
    engine there while the clutch slips, and lets the clutch in only when the gearbox input has
    caught up; ADVISOR's 1,000 rpm launch speed is for the light launches of a drive cycle."""
    trace = launch("insight2000")
    slipping = trace[(trace["time_s"] >= perf.REST_S + 0.1) & (trace["clutch"] == crank.CLUTCH_SLIPPING)]
    assert len(slipping) > 100
    assert np.allclose(slipping["engine_speed_rad_s"], 4582.0 * RAD_S_PER_RPM, rtol=1e-4)
    engaged = trace[(trace["time_s"] > slipping["time_s"].max()) & (trace["time_s"] < perf.REST_S + 10.0)]
    assert (engaged["clutch"] == crank.CLUTCH_ENGAGED).all()
    assert engaged["engine_speed_rad_s"].iloc[0] >= 4582.0 * RAD_S_PER_RPM * (1 - 1e-3)


def test_full_throttle_from_second_gear_up_is_full_assist() -> None:
    """Honda: full assist under heavy acceleration. Every full-throttle step in 2nd gear or above
    has the machine at its torque curve or the pack at its 120 V floor, none at partial assist."""
    vehicle = hevsim.load_vehicle("insight2000")
    trace = launch("insight2000")
    p, maps = vehicle.parameters, vehicle.maps
    below_governor = trace["engine_speed_rad_s"] < 0.999 * p[ima_hybrid.P.ENGINE_MAX_SPEED_RAD_S]  # not shifting
    flat_out = trace[(trace["gear"] >= 2) & below_governor
                     & (trace["clutch"] == crank.CLUTCH_ENGAGED)]
    assert len(flat_out) > 500
    cells = np.zeros(ima_hybrid.CELLS, dtype=np.int64)
    curve = np.array([ima_hybrid.motor_torque_limit(p, maps, w, cells) for w in flat_out["engine_speed_rad_s"]])
    at_curve = flat_out["motor_torque_nm"].to_numpy() >= curve * (1 - 1e-9)
    at_floor = flat_out["battery_voltage_v"].to_numpy() <= vehicle.spec.battery.min_voltage_v + 1e-6
    assert (at_curve | at_floor).all()


def test_every_published_figure_is_compared_with_its_source() -> None:
    rows = [row for name in perf.PUBLISHED for row in figures(name).published]
    assert len(rows) == sum(len(v) for v in perf.PUBLISHED.values())
    assert all(row["source"] and math.isfinite(row["error_percent"]) for row in rows)


@pytest.mark.parametrize("vehicle", SHIPPED)
def test_every_figure_is_finite_and_ordered(vehicle: str) -> None:
    """0-100 km/h (62.1 mph) takes longer than 0-60 mph; every top speed is one the car sustains."""
    f = figures(vehicle)
    assert 0.0 < f.zero_to_60_mph_s < f.zero_to_100_kmh_s < perf.SPRINT_S
    assert 0.0 < f.passing_50_to_70_mph_s < perf.SPRINT_S
    assert f.top_speed_status == "sustained" and 0.0 < f.top_speed_kmh < perf.DEMAND_MPS / MPS_PER_KMH
    assert 0.0 < f.gradeability_55_mph_percent < 100.0 * perf.GRADE_BRACKET[1] and not f.gradeability_55_mph_lower_bound


@pytest.mark.parametrize("vehicle", SHIPPED)
def test_every_top_speed_held_is_above_100_kmh(vehicle: str) -> None:
    assert figures(vehicle).top_speed_kmh > 100.0


@pytest.mark.parametrize("vehicle", SHIPPED)
def test_a_car_behind_its_demand_names_the_limit_that_binds(vehicle: str) -> None:
    """At full throttle the car is behind the trace on every step; each says what bound it."""
    trace = launch(vehicle)
    behind = trace[(trace["time_s"] >= perf.REST_S + 0.5) & (trace["speed_mps"] < trace["speed_desired_mps"] - 1.0)]
    assert len(behind) > 100
    assert (behind["limit"].astype(str) != "none").all()


@pytest.mark.parametrize("vehicle", SHIPPED)
def test_a_car_on_a_grade_too_steep_names_the_limit_that_binds(vehicle: str) -> None:
    """80 km/h asked up a 50 % grade, beyond every shipped car's gradeability: wherever the car
    is behind the trace, the trace says what bound it."""
    speed = 80.0 * MPS_PER_KMH
    cycle = hevsim.DriveCycle("wall", np.array([0.0, 60.0]), np.full(2, speed), np.full(2, 0.50))
    trace = hevsim.simulate(vehicle, cycle, perf.PERFORMANCE_STEP_S).trace
    behind = trace[(trace["time_s"] >= 1.0) & (trace["speed_mps"] < trace["speed_desired_mps"] - 1.0)]
    assert len(behind) > 100
    assert (behind["limit"].astype(str) != "none").all(), behind["limit"].astype(str).value_counts()


@pytest.mark.parametrize("vehicle", SHIPPED)
def test_full_throttle_runs_close_their_energy_balance(vehicle: str) -> None:
    cycle = hevsim.DriveCycle("wot", np.array([0.0, perf.REST_S, perf.REST_S + 1.0, 40.0]),
                              np.array([0.0, 0.0, perf.DEMAND_MPS, perf.DEMAND_MPS]))
    s = hevsim.simulate(vehicle, cycle, perf.PERFORMANCE_STEP_S, trace=False).summary
    assert abs(s.energy_balance_residual_j) <= 1e-9 * s.energy_throughput_j


@pytest.mark.parametrize("vehicle", ("insight2000", "advisor_small_conventional", "leaf2016"))
def test_figures_have_converged_at_the_default_step(vehicle: str) -> None:
    """Halving the default step twice moves no figure by more than 0.5 %."""
    coarse, fine = figures(vehicle), figures(vehicle, perf.PERFORMANCE_STEP_S / 4)
    for field in perf.FIGURES:
        assert getattr(coarse, field) == pytest.approx(getattr(fine, field), rel=0.005), field


def test_gradeability_is_the_edge_between_held_and_not() -> None:
    vehicle = hevsim.load_vehicle("advisor_small_conventional")
    edge = figures("advisor_small_conventional").gradeability_55_mph_percent / 100.0
    speed = 55.0 * hevsim.units.MPS_PER_MPH
    assert perf.holds(vehicle, speed, edge, perf.PERFORMANCE_STEP_S)
    assert not perf.holds(vehicle, speed, edge + 3 * perf.GRADE_RESOLUTION, perf.PERFORMANCE_STEP_S)


def test_no_gradeability_where_the_flat_is_not_held() -> None:
    """A car that cannot hold 55 mph on the flat has no gradeability at 55 mph (it had read 0 %)."""
    heavy = hevsim.variant("insight2000", {"chassis.mass_kg": [50000.0]}, 0)
    assert not perf.holds(heavy, 55.0 * hevsim.units.MPS_PER_MPH, 0.0, perf.PERFORMANCE_STEP_S)
    assert math.isnan(perf.gradeability(heavy, 55.0 * hevsim.units.MPS_PER_MPH, perf.PERFORMANCE_STEP_S)[0])


def test_time_to_interpolates_within_the_step() -> None:
    trace = pd.DataFrame({"time_s": [0.0, 1.0, 2.0, 3.0], "speed_mps": [0.0, 2.0, 4.0, 6.0]})
    assert perf.time_to(trace, 3.0, 0.0) == pytest.approx(1.5)
    assert perf.time_to(trace, 3.0, 0.5) == pytest.approx(1.0)
    assert math.isnan(perf.time_to(trace, 7.0, 0.0))

