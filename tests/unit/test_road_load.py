"""Road load given as coast-down coefficients, F = A + B·v + C·v² (components/vehicle.py): the
units, the physical form as its special case, the linear term's loss, and bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import hevsim
from hevsim.batch import checked_variants, parameter_rows
from hevsim.components import vehicle
from hevsim.results import road_load
from hevsim.units import N_PER_LBF, polynomial_in_si
from hevsim.vehicles.schema import AXLE_LOSS, CoastDownLbfMph

from ..helpers import DELETE, LBF_N, MPH_MPS, coast_down_of, edit, spec, write_vehicle
from ..invariants.test_every_step import step_balance_residual, trace_balance_residual

PHYSICAL = ("rolling_resistance_coefficient", "drag_coefficient", "frontal_area_m2")
ENERGY = {"ima_parallel": "fuel_g", "conventional": "fuel_g", "bev": "battery_net_energy_j"}


def coast_down_vehicle(tmp_path: Path, name: str, units: str = "si", b_n_per_mps: float = 0.0) -> hevsim.Vehicle:
    path = write_vehicle(tmp_path, coast_down_of(spec(name), units, b_n_per_mps), f"{name}_{units}.json")
    return hevsim.load_vehicle(path)


def mid_speeds(trace: pd.DataFrame, dt: float) -> np.ndarray:
    """Each step's mean speed, (v_k + v_{k+1})/2, m/s: a topology without discrete choices drives
    a step in one piece, at that speed."""
    return trace.speed_mps.to_numpy() + 0.5 * dt * trace.acceleration_mps2.to_numpy()


# --- units --------------------------------------------------------------------------------------

def test_pound_force_is_the_avoirdupois_pound_at_standard_gravity() -> None:
    assert N_PER_LBF == LBF_N and N_PER_LBF == pytest.approx(0.45359237 * 9.80665, rel=1e-15)


def test_lbf_mph_coefficients_in_si() -> None:
    """A lbf → N; B lbf/mph → N/(m/s) times 4.44822/0.44704; C lbf/mph² times 4.44822/0.44704²."""
    record = CoastDownLbfMph(units="lbf_mph", a_lbf=30.08, b_lbf_per_mph=0.0713, c_lbf_per_mph2=0.02023)
    a, b, c = record.in_si()
    assert a == pytest.approx(30.08 * LBF_N, rel=1e-15)
    assert b == pytest.approx(0.0713 * LBF_N / MPH_MPS, rel=1e-15)
    assert c == pytest.approx(0.02023 * LBF_N / MPH_MPS**2, rel=1e-15)
    assert polynomial_in_si((1.0, 1.0, 1.0), 1.0, 1.0) == (1.0, 1.0, 1.0)


def test_coast_down_slots_and_coefficients_are_inverse() -> None:
    """f_r = A/(M·g), C_d·A_front = 2C/ρ, and back: A = f_r·M·g, C = ½ρ·C_d·A_front."""
    slots = vehicle.coast_down_slots(140.0, 2.5, 0.42, 1500.0, 9.81, 1.2)
    assert slots["rolling_resistance_coefficient"] == pytest.approx(140.0 / (1500.0 * 9.81), rel=1e-15)
    back = vehicle.coast_down_coefficients(1500.0, 9.81, 1.2, **slots)
    assert back == pytest.approx({"road_load_a_n": 140.0, "road_load_b_n_per_mps": 2.5,
                                  "road_load_c_n_per_mps2": 0.42}, rel=1e-15)


# --- the physical form is the special case B = 0 -----------------------------------------------

@pytest.mark.parametrize("units", ["si", "lbf_mph"])
@pytest.mark.parametrize("name", ["insight2000", "leaf2016", "advisor_small_conventional"])
def test_equivalent_coefficients_simulate_the_same_car(tmp_path: Path, name: str, units: str) -> None:
    """The shipped car and the same road load written as coast-down coefficients: the same fuel
    (the Leaf: battery energy) on UDDS within 1e-9, the same road-load losses."""
    shipped = hevsim.simulate(name, "udds", trace=False).summary
    coast = hevsim.simulate(coast_down_vehicle(tmp_path, name, units), "udds", trace=False).summary
    energy = ENERGY[shipped.powertrain_kind]
    assert getattr(shipped, energy) != 0.0
    assert getattr(coast, energy) == pytest.approx(getattr(shipped, energy), rel=1e-9)
    for term in ("rolling_resistance_loss_j", "aerodynamic_drag_loss_j"):
        assert coast.energy_balance_j[term] == pytest.approx(shipped.energy_balance_j[term], rel=1e-9)


def test_summary_gives_the_road_load_in_the_files_form(tmp_path: Path) -> None:
    """A coast-down vehicle's summary: its mass and A, B, C in SI; a physical one's: f_r, C_d, A_front."""
    raw = spec("leaf2016")
    chassis = raw["chassis"]
    coast = hevsim.simulate(coast_down_vehicle(tmp_path, "leaf2016", b_n_per_mps=3.0), "udds", 1.0,
                            trace=False).summary
    assert coast.vehicle == pytest.approx({
        "mass_kg": chassis["mass_kg"], "road_load_b_n_per_mps": 3.0,
        "road_load_a_n": chassis["rolling_resistance_coefficient"] * chassis["mass_kg"] * chassis["gravity_m_s2"],
        "road_load_c_n_per_mps2": 0.5 * chassis["air_density_kg_m3"] * chassis["drag_coefficient"]
        * chassis["frontal_area_m2"]}, rel=1e-12)
    physical = hevsim.simulate("leaf2016", "udds", 1.0, trace=False).summary
    assert physical.vehicle == {key: chassis.get(key, 0.0) for key in ("mass_kg", *PHYSICAL, *AXLE_LOSS)}


# --- the axle's loss ----------------------------------------------------------------------------

def test_axle_loss_is_advisors_torque_at_the_wheels() -> None:
    """WH_INSIGHT: 1.6 N·m at 0 kg to 9.6 N·m at 2000 kg of test mass; at the Insight's 1000 kg on
    0.275 m wheels, 5.6 N·m, 20.4 N."""
    assert vehicle.axle_loss(1000.0, 1.6, 0.004, 0.275) == pytest.approx(5.6 / 0.275, rel=1e-15)
    assert vehicle.axle_loss(2000.0, 1.6, 0.004, 0.275) * 0.275 == pytest.approx(9.6, rel=1e-15)


@pytest.mark.parametrize("name", ["insight2000", "advisor_small_conventional", "prius_jpn"])
def test_axle_loss_is_dissipated_with_the_rolling_resistance(tmp_path: Path, name: str) -> None:
    """On a level cycle the rolling force is constant while the car moves: the run's rolling loss
    is (f_r·M·g + (T₀ + k·M)/r)·distance; the file without its axle loss gives f_r·M·g·distance,
    and burns less."""
    c = hevsim.load_vehicle(name).spec.chassis
    drag_n = vehicle.axle_loss(c.mass_kg, c.axle_loss_torque_nm, c.axle_loss_torque_per_kg_nm, c.wheel_radius_m)
    assert drag_n > 0.0
    tyres_n = c.rolling_resistance_coefficient * c.mass_kg * c.gravity_m_s2
    shipped = hevsim.simulate(name, "udds", trace=False).summary
    assert shipped.energy_balance_j["rolling_resistance_loss_j"] == pytest.approx(
        (tyres_n + drag_n) * shipped.distance_m, rel=1e-12)
    raw = spec(name)
    for key in AXLE_LOSS:
        raw = edit(raw, f"chassis.{key}", DELETE)
    bare = hevsim.simulate(write_vehicle(tmp_path, raw), "udds", trace=False).summary
    assert bare.energy_balance_j["rolling_resistance_loss_j"] == pytest.approx(tyres_n * bare.distance_m, rel=1e-12)
    assert bare.fuel_g < shipped.fuel_g


# --- the linear term ----------------------------------------------------------------------------

B_N_PER_MPS = 5.0  # ten times a car's, so that its share of the loss is plain


def test_linear_term_dissipates_b_v_squared(tmp_path: Path) -> None:
    """On a level cycle, each step's rolling-resistance loss is (A + B·v)·v at its mean speed and
    its drag loss C·v³; the run's rolling-resistance loss is A·distance + ∫B·v² dt."""
    dt = 0.1
    car = coast_down_vehicle(tmp_path, "leaf2016", b_n_per_mps=B_N_PER_MPS)
    a, b, c = car.spec.chassis.coast_down.in_si()
    run = hevsim.simulate(car, "udds", dt)
    trace = run.trace
    assert (trace.grade == 0.0).all()
    v = mid_speeds(trace, dt)
    np.testing.assert_allclose(trace.rolling_resistance_loss_w, (a + b * v) * v, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(trace.aerodynamic_drag_loss_w, c * v**3, rtol=1e-12, atol=1e-9)
    linear_j = b * float(np.sum(v * v)) * dt
    total = run.summary.energy_balance_j["rolling_resistance_loss_j"]
    assert total == pytest.approx(a * run.summary.distance_m + linear_j, rel=1e-12)
    without = hevsim.simulate(coast_down_vehicle(tmp_path, "leaf2016"), "udds", dt, trace=False).summary
    assert total - without.energy_balance_j["rolling_resistance_loss_j"] == pytest.approx(linear_j, rel=1e-6)
    assert without.energy_balance_j["aerodynamic_drag_loss_j"] == pytest.approx(
        run.summary.energy_balance_j["aerodynamic_drag_loss_j"], rel=1e-9)


@pytest.mark.parametrize("name", ["insight2000", "leaf2016", "advisor_small_conventional"])
def test_energy_balance_closes_with_a_linear_term(tmp_path: Path, name: str) -> None:
    """Sources = sinks over the run and at every step, to 1e-9 of the throughput; no loss negative."""
    dt = 0.1
    run = hevsim.simulate(coast_down_vehicle(tmp_path, name, "lbf_mph", B_N_PER_MPS), "udds", dt)
    s = run.summary
    assert abs(s.energy_balance_residual_j) <= 1e-9 * s.energy_throughput_j
    assert trace_balance_residual(run.trace, dt) == [] and step_balance_residual(run.trace) == []
    assert min(v for k, v in s.energy_balance_j.items() if k.endswith("_loss_j")) >= -1e-6
    shipped = hevsim.simulate(name, "udds", dt, trace=False).summary
    assert getattr(s, ENERGY[s.powertrain_kind]) > getattr(shipped, ENERGY[s.powertrain_kind])


def test_mass_override_scales_the_constant_term_with_the_normal_force(tmp_path: Path) -> None:
    """A batch's heavier variant keeps f_r = A/(M_file·g): its A is A·M/M_file; B and C stay."""
    car = coast_down_vehicle(tmp_path, "leaf2016", b_n_per_mps=2.0)
    mass = car.spec.chassis.mass_kg
    row = parameter_rows(car, checked_variants(car, {"chassis.mass_kg": [1.25 * mass]}), 0, 1)[0]
    a, b, c = car.spec.chassis.coast_down.in_si()
    assert road_load(row, coast_down=True) == pytest.approx(
        {"mass_kg": 1.25 * mass, "road_load_a_n": 1.25 * a, "road_load_b_n_per_mps": b,
         "road_load_c_n_per_mps2": c}, rel=1e-12)


# --- bad input ----------------------------------------------------------------------------------

COAST_DOWN = {"units": "lbf_mph", "a_lbf": 20.0, "b_lbf_per_mph": 0.1, "c_lbf_per_mph2": 0.015}


def without_road_load() -> dict:
    raw = spec("insight2000")
    for key in PHYSICAL:
        raw = edit(raw, f"chassis.{key}", DELETE)
    return raw


def coast_down_only(**record) -> dict:
    return edit(without_road_load(), "chassis.coast_down", {**COAST_DOWN, **record})


@pytest.mark.parametrize("raw, fragments", [
    (edit(spec("insight2000"), "chassis.coast_down", COAST_DOWN),
     ("chassis.coast_down: expected either coast_down or rolling_resistance_coefficient", "not both")),
    (edit(spec("insight2000"), "chassis.coast_down", {"units": "si", "a_n": 90.0, "b_n_per_mps": 0.0,
                                                       "c_n_per_mps2": 0.3}),
     ("chassis.coast_down: expected either",)),
    (edit(edit(spec("insight2000"), "chassis.drag_coefficient", DELETE), "chassis.frontal_area_m2", DELETE),
     ("chassis.drag_coefficient: expected this key (it is required), or the road load as coast_down",)),
    (without_road_load(), ("chassis.rolling_resistance_coefficient: expected this key (it is required)",)),
    (coast_down_only(a_lbf=-20.0), ("chassis.coast_down.a_lbf: expected greater than 0, got -20.0",)),
    (coast_down_only(b_lbf_per_mph=-0.1), ("chassis.coast_down.b_lbf_per_mph: expected greater than or equal to 0",)),
    (coast_down_only(c_lbf_per_mph2=0.0), ("chassis.coast_down.c_lbf_per_mph2: expected greater than or equal",)),
    (coast_down_only(c_lbf_per_mph2=0.45), ("chassis.coast_down.c_lbf_per_mph2: expected less than or equal",)),
    (edit(without_road_load(), "chassis.coast_down", {"units": "si", "a_n": 30.0, "b_n_per_mps": 0.1,
                                                       "c_n_per_mps2": 0.02}),
     ("chassis.coast_down.c_n_per_mps2: expected greater than or equal to 0.1",)),
    (edit(coast_down_only(), "chassis.axle_loss_torque_nm", 1.6),
     ("chassis.axle_loss_torque_nm: expected no axle loss beside coast_down, whose A includes",)),
    (coast_down_only(units="imperial"), ("chassis.coast_down.units: expected one of 'si', 'lbf_mph'", "'imperial'")),
    (coast_down_only(units="si"), ("chassis.coast_down.a_lbf: expected no such key", "a_n, b_n_per_mps")),
    (coast_down_only(a_lbf="20"), ("chassis.coast_down.a_lbf: expected a valid number",)),
    (edit(coast_down_only(), "chassis.coast_down.units", DELETE), ("chassis.coast_down.units: expected this key",)),
], ids=["both", "both_si", "partial", "neither", "negative_a", "negative_b", "zero_c", "c_in_si_as_lbf",
        "c_in_lbf_as_si", "axle_loss_beside_coast_down",
        "unknown_units", "keys_of_other_units", "text", "no_units"])
def test_bad_road_load_is_refused_in_one_line(tmp_path: Path, raw: dict, fragments: tuple[str, ...]) -> None:
    path = write_vehicle(tmp_path, raw)
    with pytest.raises(hevsim.InputError) as error:
        hevsim.load_vehicle(path)
    message = str(error.value)
    assert "\n" not in message and message.startswith(f"{path}: chassis"), message
    for fragment in fragments:
        assert fragment in message, message


def test_a_batch_offers_only_the_road_load_keys_the_file_has(tmp_path: Path) -> None:
    car = coast_down_vehicle(tmp_path, "leaf2016")
    with pytest.raises(hevsim.InputError) as error:
        checked_variants(car, {"chassis.drag_coefficient": [0.3]})
    message = str(error.value)
    assert "chassis.drag_coefficient: expected a value a batch can vary" in message
    assert "chassis.mass_kg" in message and "chassis.frontal_area_m2" not in message
