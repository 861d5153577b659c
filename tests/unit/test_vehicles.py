"""Vehicle files: the shipped vehicles, their conversion to SI, the gearbox loss map, and bad input.

Values: src/hevsim/vehicles/{thesis,insight2000}.json and the ADVISOR Insight tables beside them
(ESS_NIMH6 module x 20 in series, TX_5SPD_SI_INSIGHT ratios, tx_insight_26_50_5 efficiencies).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from hevsim.components.interpolation import KNOTS
from hevsim.errors import InputError
from hevsim.powertrains.ima_hybrid import P
from hevsim.units import MPS_PER_KMH, MPS_PER_MPH
from hevsim.vehicles import kinds, list_vehicles, load_vehicle, tables

from ..helpers import DELETE, SHIPPED, edit, spec, write_vehicle

DATA = SHIPPED / "data"


# --- shipped vehicles ---------------------------------------------------------------------------

def test_list_vehicles() -> None:
    assert list_vehicles() == ["advisor_small_conventional", "advisor_small_series", "fusion2012", "insight2000",
                               "leaf2016", "prius_jpn", "thesis", "volt2016"]


@pytest.mark.parametrize("name", ["thesis", "insight2000"])
def test_shipped_vehicle_loads_with_finite_parameters(name: str) -> None:
    """One value per slot of the hybrid's parameter record, all finite but the thesis's ideal
    battery's infinite max voltage; every table finite but the downshift speeds a file leaves
    out (NaN: the default, worked out as the car drives)."""
    v = load_vehicle(name)
    assert v.name == name and v.kind == "ima_parallel" and v.parameters.shape == (len(P),)
    finite = np.isfinite(v.parameters)
    assert finite[P.BATTERY_MAX_VOLTAGE_V] == (name != "thesis")
    finite[P.BATTERY_MAX_VOLTAGE_V] = True
    assert finite.all()
    for field, array in zip(v.maps._fields, v.maps, strict=True):
        assert np.isfinite(array).all() or (field == "downshift_speeds_mps" and np.isnan(array).all()), field


# P slot -> the key of the vehicle file whose value it holds, unchanged (already SI). Keys the
# shipped files leave out hold the schema's default (DEFAULTS).
COMMON = {
    P.MASS_KG: "chassis.mass_kg", P.GRAVITY_M_S2: "chassis.gravity_m_s2",
    P.AIR_DENSITY_KG_M3: "chassis.air_density_kg_m3", P.DRAG_COEFFICIENT: "chassis.drag_coefficient",
    P.FRONTAL_AREA_M2: "chassis.frontal_area_m2",
    P.ROLLING_RESISTANCE_COEFFICIENT: "chassis.rolling_resistance_coefficient",
    P.AXLE_LOSS_TORQUE_NM: "chassis.axle_loss_torque_nm",
    P.AXLE_LOSS_TORQUE_PER_KG_NM: "chassis.axle_loss_torque_per_kg_nm",
    P.WHEEL_RADIUS_M: "chassis.wheel_radius_m", P.WHEEL_INERTIA_KG_M2: "chassis.wheel_inertia_kg_m2",
    P.MASS_FACTOR_CONSTANT: "chassis.mass_factor_constant",
    P.MASS_FACTOR_PER_RATIO_SQUARED: "chassis.mass_factor_per_ratio_squared",
    P.ENGINE_IDLE_SPEED_RAD_S: "engine.idle_speed_rad_s", P.ENGINE_LAUNCH_SPEED_RAD_S: "engine.launch_speed_rad_s",
    P.ENGINE_MAX_SPEED_RAD_S: "engine.max_speed_rad_s", P.FUEL_LHV_J_PER_G: "engine.fuel_lhv_j_per_g",
    P.ENGINE_REV_RATE_RAD_S2: "engine.rev_rate_rad_s2", P.MIN_TIME_IN_GEAR_S: "transmission.min_time_in_gear_s",
    P.MOTOR_TORQUE_SCALE: "motor.torque_scale",
    P.BATTERY_CAPACITY_AH: "battery.capacity_ah", P.SOC_INITIAL: "battery.soc_initial",
    P.ACCESSORY_ELECTRICAL_W: "accessory.electrical_load_w",
    P.SOC_LOW: "control.soc_low", P.SOC_HIGH: "control.soc_high",
    P.ENGINE_MIN_ON_S: "control.engine_min_on_s", P.ENGINE_MIN_OFF_S: "control.engine_min_off_s",
}
INSIGHT_ONLY = {
    P.BATTERY_COULOMBIC_EFFICIENCY: "battery.coulombic_efficiency",
    P.BATTERY_MIN_VOLTAGE_V: "battery.min_voltage_v", P.BATTERY_MAX_VOLTAGE_V: "battery.max_voltage_v",
    P.ASSIST_TORQUE_THRESHOLD_NM: "control.assist_driveline_torque_threshold_nm",
    P.ASSIST_MIN_FRACTION: "control.assist_min_fraction_of_motor_torque",
    P.ASSIST_SLOPE: "control.assist_slope",
    P.ASSIST_MAX_FRACTION: "control.assist_max_fraction_of_motor_torque",
    P.REGEN_TORQUE_THRESHOLD_NM: "control.regen_driveline_torque_threshold_nm",
    P.REGEN_SLOPE: "control.regen_slope", P.REGEN_MAX_FRACTION: "control.regen_max_fraction_of_motor_torque",
    P.ENGINE_OFF_BELOW_SPEED_MPS: "control.engine_off_below_speed_mps",
    P.CHARGE_BELOW_SOC: "control.charge_below_soc",
    P.CHARGE_TORQUE_PER_SOC_NM: "control.charge_torque_per_soc_nm",
    P.WARM_FRACTION_OF_THERMOSTAT: "control.engine_warm_fraction_of_thermostat",
    P.FULL_ASSIST_ABOVE_ENGINE_LOAD: "control.full_assist_above_engine_load",
    P.ASSIST_MIN_ACCELERATION_MPS2: "control.assist_min_acceleration_mps2",
    P.ACCESSORY_MECHANICAL_W: "accessory.mechanical_load_w",
    P.ENGINE_HEAT_CAPACITY_J_PER_K: "engine.thermal.heat_capacity_j_per_k",
    P.ENGINE_CONDUCTANCE_W_PER_K: "engine.thermal.conductance_to_ambient_w_per_k",
    P.EXHAUST_FRACTION_AT_LOW_SPEED: "engine.thermal.exhaust_fraction_of_waste_heat_at_low_speed",
    P.EXHAUST_FRACTION_AT_HIGH_SPEED: "engine.thermal.exhaust_fraction_of_waste_heat_at_high_speed",
    P.THERMOSTAT_C: "engine.thermal.thermostat_c",
    P.ENGINE_TEMPERATURE_INITIAL_C: "engine.thermal.thermostat_c",  # a run starts warm unless told otherwise
    P.COLD_EFFICIENCY_OFFSET_C: "engine.thermal.cold_efficiency_offset_c",
    P.COLD_EFFICIENCY_LAG_K: "engine.thermal.cold_efficiency_lag_k",
    P.COLD_EFFICIENCY_MINIMUM: "engine.thermal.cold_efficiency_minimum",
}
THESIS_ONLY = {
    P.ENGINE_RATED_POWER_W: "control.engine_rated_power_w", P.MOTOR_RATED_POWER_W: "control.motor_rated_power_w",
    P.ASSIST_MIN_THROTTLE: "control.assist_min_throttle", P.REGEN_MIN_BRAKE: "control.regen_min_brake",
}
# Keys stored converted: (P slot, factor to SI); the final drive as the ratio to the file's own.
CONVERTED = {"control.regen_min_speed_kmh": (P.REGEN_MIN_SPEED_MPS, MPS_PER_KMH),
             "control.regen_min_speed_mph": (P.REGEN_MIN_SPEED_MPS, MPS_PER_MPH)}
RELATIVE = {"transmission.final_drive_ratio": P.FINAL_DRIVE_SCALE}
DEFAULTS = {"chassis.wheel_inertia_kg_m2": 0.0, "chassis.mass_factor_constant": 0.0,
            "chassis.mass_factor_per_ratio_squared": 0.0, "chassis.air_density_kg_m3": 1.2,
            "chassis.gravity_m_s2": 9.81, "engine.fuel_lhv_j_per_g": 42_600.0, "engine.rev_rate_rad_s2": 500.0,
            "transmission.min_time_in_gear_s": 1.0, "motor.torque_scale": 1.0,
            "accessory.mechanical_load_w": 0.0, "chassis.axle_loss_torque_nm": 0.0,
            "chassis.axle_loss_torque_per_kg_nm": 0.0}


def file_value(raw: dict, dotted: str) -> float:
    """The value of a dotted key in a vehicle file, or the schema's default if the file leaves it out."""
    node = raw
    for key in dotted.split("."):
        if key not in node:
            return DEFAULTS[dotted]
        node = node[key]
    return node


@pytest.mark.parametrize("name, extra", [("insight2000", INSIGHT_ONLY), ("thesis", THESIS_ONLY)])
def test_parameter_vector_copies_si_values(name: str, extra: dict) -> None:
    """Keys already in SI land unchanged in their P slot."""
    p, raw = load_vehicle(name).parameters, spec(name)
    for slot, dotted in {**COMMON, **extra}.items():
        assert p[slot] == file_value(raw, dotted), f"{slot.name} <- {dotted}"


def test_keys_left_out_hold_the_schema_defaults() -> None:
    """The shipped files leave the engine's rev rate, the gear's minimum time and the motor's
    torque scale to their defaults: 500 rad/s², 1 s, 1."""
    for name in ("thesis", "insight2000"):
        p, raw = load_vehicle(name).parameters, spec(name)
        assert "rev_rate_rad_s2" not in raw["engine"] and "min_time_in_gear_s" not in raw["transmission"]
        assert (p[P.ENGINE_REV_RATE_RAD_S2], p[P.MIN_TIME_IN_GEAR_S], p[P.MOTOR_TORQUE_SCALE]) == (500.0, 1.0, 1.0)


def test_slots_put_every_key_where_this_table_says() -> None:
    """kinds.SLOTS["ima_parallel"], which the loader and the batch both read, against the tables
    above: each key goes to the same slots, with the same conversion; no key besides."""
    slots = kinds.SLOTS["ima_parallel"]
    expected: dict[str, set] = {}
    for slot, dotted in {**COMMON, **INSIGHT_ONLY, **THESIS_ONLY}.items():
        expected.setdefault(dotted, set()).add(slot)
    assert set(slots) == set(expected) | set(CONVERTED) | set(RELATIVE)
    for dotted, entries in expected.items():
        assert set(slots[dotted].entries) == entries and len(slots[dotted].entries) == len(entries), dotted
        assert (slots[dotted].to_si, slots[dotted].relative) == (1.0, False), dotted
    for dotted, (slot, factor) in CONVERTED.items():
        assert slots[dotted].entries == (slot,) and slots[dotted].to_si == factor and not slots[dotted].relative
    for dotted, slot in RELATIVE.items():
        assert slots[dotted].entries == (slot,) and slots[dotted].relative


def test_insight_parameter_vector_conversions() -> None:
    """regen_min_speed 10 mph = 4.4704 m/s; crank inertia = engine 0.1 + rotor 0.0507 kg·m²; the
    final drive at its own ratio; the warm-up model on at 25 °C; Honda's strategy."""
    v = load_vehicle("insight2000")
    p = v.parameters
    assert p[P.REGEN_MIN_SPEED_MPS] == pytest.approx(4.4704, rel=1e-12)
    assert p[P.CRANK_INERTIA_KG_M2] == pytest.approx(0.1507, rel=1e-12)
    assert p[P.FINAL_DRIVE_SCALE] == 1.0
    assert p[P.THERMAL_MODEL] == 1.0 and p[P.AMBIENT_C] == 25.0
    assert p[P.ACCESSORY_MECHANICAL_W] == 0.0  # the hybrid's accessories are electrical
    assert v.strategy == "honda_ima"


def test_thesis_parameter_vector_conversions() -> None:
    """regen_min_speed 16 km/h = 4.444 m/s; the constant-voltage battery has no voltage window
    and no coulombic loss; no warm-up model; the thesis's rules."""
    v = load_vehicle("thesis")
    p = v.parameters
    assert p[P.REGEN_MIN_SPEED_MPS] == pytest.approx(16.0 / 3.6, rel=1e-12)
    assert p[P.BATTERY_COULOMBIC_EFFICIENCY] == 1.0
    assert p[P.BATTERY_MIN_VOLTAGE_V] == 0.0 and p[P.BATTERY_MAX_VOLTAGE_V] == np.inf
    assert p[P.CRANK_INERTIA_KG_M2] == 0.0 and p[P.THERMAL_MODEL] == 0.0
    assert v.strategy == "thesis_rules"


@pytest.mark.parametrize("name", ["thesis", "insight2000"])
def test_transmission_maps(name: str) -> None:
    """Overall ratios = gear × 3.21 (TX_5SPD_SI_INSIGHT); upshift 24/40/64/75 km/h in m/s (24 → 6.667)."""
    maps = load_vehicle(name).maps
    np.testing.assert_allclose(maps.overall_ratios, np.array([3.46, 1.75, 1.1, 0.86, 0.71]) * 3.21, rtol=1e-15)
    np.testing.assert_allclose(maps.upshift_speeds_mps, np.array([24.0, 40.0, 64.0, 75.0]) / 3.6, rtol=1e-15)
    assert maps.upshift_speeds_mps[0] == pytest.approx(6.667, abs=5e-4)


def test_insight_battery_pack_is_20_modules_in_series() -> None:
    """ESS_NIMH6 per-module Voc and resistances × 20: e.g. Voc(0.6) = 20 × 7.7294 V."""
    maps = load_vehicle("insight2000").maps
    module = np.genfromtxt(DATA / "insight_battery_module.csv", delimiter=",", names=True)
    np.testing.assert_array_equal(maps.battery_soc[KNOTS], module["soc"])
    np.testing.assert_allclose(maps.battery_open_circuit_v, 20 * module["voc_module_V"], rtol=1e-15)
    np.testing.assert_allclose(maps.battery_discharge_resistance_ohm, 20 * module["r_discharge_module_ohm"], rtol=1e-15)
    np.testing.assert_allclose(maps.battery_charge_resistance_ohm, 20 * module["r_charge_module_ohm"], rtol=1e-15)
    assert maps.battery_open_circuit_v[6] == pytest.approx(154.588)


def test_thesis_battery_is_flat_144_v_without_resistance() -> None:
    maps = load_vehicle("thesis").maps
    np.testing.assert_array_equal(maps.battery_open_circuit_v, [144.0, 144.0])
    np.testing.assert_array_equal(maps.battery_discharge_resistance_ohm, [0.0, 0.0])
    np.testing.assert_array_equal(maps.battery_charge_resistance_ohm, [0.0, 0.0])


# --- gearbox loss map ---------------------------------------------------------------------------

def insight_efficiency() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return tables.grid_map(DATA / "insight_transmission_efficiency_map.csv", "output_speed_rad_s",
                           "output_torque_Nm", "efficiency", by="gear")


def test_gearbox_loss_from_efficiency_is_finite_non_negative_and_exact_at_valid_cells() -> None:
    """tx_insight_26_50_5: loss = T(1/η − 1) driving, |T|(1 − η) braking, where 0 < η < 1."""
    speed, torque, eff = insight_efficiency()
    assert eff.shape == (5, 26, 50)
    loss = tables.gearbox_loss_from_efficiency(torque, eff)
    assert loss.shape == eff.shape
    assert np.isfinite(loss).all() and (loss >= 0.0).all()
    t = np.broadcast_to(torque, eff.shape)
    valid = (eff > 0.0) & (eff < 1.0)
    driving, braking = valid & (t > 0.0), valid & (t < 0.0)
    assert driving.sum() > 2000 and braking.sum() > 2000
    np.testing.assert_allclose(loss[driving], t[driving] * (1.0 / eff[driving] - 1.0), rtol=1e-12)
    np.testing.assert_allclose(loss[braking], -t[braking] * (1.0 - eff[braking]), rtol=1e-12)
    np.testing.assert_array_equal(load_vehicle("insight2000").maps.gearbox_loss_nm[..., 1:-1], loss)


@pytest.mark.parametrize("name", ["insight2000", "advisor_small_conventional", "advisor_small_series"])
def test_gearbox_loss_beyond_the_map_follows_its_last_cells_line(name: str) -> None:
    """Beyond its last torques (±700 N·m; ±1,000 N·m for the series car's reduction), where first
    gear carries up to 1,525 N·m, a map's loss goes on along the line of its last cell at each
    speed (ADVISOR made these maps from a loss model linear in torque), not held at its edge."""
    from hevsim.components.transmission import loss_torque

    maps = load_vehicle(name).maps
    prefix = "reduction" if name == "advisor_small_series" else "gearbox"
    speed, torque, loss = (getattr(maps, f"{prefix}_{what}") for what in ("speed_rad_s", "torque_nm", "loss_nm"))
    knots = torque[KNOTS]
    assert knots[0] == -tables.FAR_TORQUE_NM and knots[-1] == tables.FAR_TORQUE_NM
    edge_low, edge_high = knots[1], knots[-2]
    for gear in range(loss.shape[0]):
        for w in (6.0, 41.3, 80.0):
            def at(t):
                return loss_torque(gear, w, t, speed, torque, loss, (0, 0))[0]
            for edge, inner, beyond in ((edge_high, knots[-3], 1.5 * edge_high), (edge_low, knots[2], 1.5 * edge_low)):
                slope = max((at(edge) - at(inner)) / abs(edge - inner), 0.0)
                assert at(beyond) == pytest.approx(at(edge) + slope * abs(beyond - edge), rel=1e-12)
                assert at(beyond) >= at(edge) > 0.0


def test_constant_gearbox_efficiency_gives_five_percent_loss() -> None:
    """η = 0.95 (thesis.json): loss = 0.05·|T| at any speed and torque, every gear, exact under bilinear."""
    from hevsim.components.transmission import loss_torque

    maps = load_vehicle("thesis").maps
    speed, torque, loss = maps.gearbox_speed_rad_s, maps.gearbox_torque_nm, maps.gearbox_loss_nm
    assert loss.shape[0] == 5
    for gear in range(5):
        for w in (0.0, 12.3, 400.0):
            for t in (-900.0, -3.0, 0.0, 47.5, 1200.0):
                loss_nm = loss_torque(gear, w, t, speed, torque, loss, (0, 0))[0]
                assert loss_nm == pytest.approx(0.05 * abs(t), rel=1e-12, abs=1e-12)


# --- tables found beside the file ---------------------------------------------------------------

def test_copied_file_uses_shipped_tables_or_the_ones_beside_it(tmp_path: Path) -> None:
    """A table beside the vehicle file wins over the shipped one of the same name."""
    path = write_vehicle(tmp_path, spec("insight2000"))
    shipped = load_vehicle(path).maps.fuel_rate_g_s
    np.testing.assert_array_equal(shipped, load_vehicle("insight2000").maps.fuel_rate_g_s)
    text = (DATA / "insight_engine_fuel_map.csv").read_text(encoding="utf-8").splitlines()
    doubled = [text[0]] + [",".join(row.split(",")[:3] + [str(2 * float(row.split(",")[3]))]) for row in text[1:]]
    (tmp_path / "insight_engine_fuel_map.csv").write_text("\n".join(doubled) + "\n", encoding="utf-8")
    np.testing.assert_allclose(load_vehicle(path).maps.fuel_rate_g_s, 2 * shipped, rtol=1e-15)


# --- bad input: one-line InputError naming the file and the field --------------------------------

def expect_error(path: Path, *fragments: str) -> str:
    with pytest.raises(InputError) as caught:
        load_vehicle(path)
    message = str(caught.value)
    assert "\n" not in message
    assert str(path) in message
    for fragment in fragments:
        assert fragment in message, f"{fragment!r} not in {message!r}"
    return message


@pytest.mark.parametrize("vehicle, dotted, value, field", [
    ("insight2000", "colour", "red", "colour"),
    ("insight2000", "chassis.mass_kgg", 1000.0, "chassis.mass_kgg"),
    ("insight2000", "chassis.mass_kg", -5.0, "chassis.mass_kg"),
    ("insight2000", "chassis.drag_coefficient", 0.0, "chassis.drag_coefficient"),
    ("insight2000", "chassis.mass_kg", "heavy", "chassis.mass_kg"),
    ("insight2000", "transmission.gear_ratios", [3.46, "x", 1.1, 0.86, 0.71], "transmission.gear_ratios.1"),
    ("insight2000", "chassis.mass_kg", DELETE, "chassis.mass_kg"),
    ("thesis", "motor", DELETE, "motor"),
    ("insight2000", "battery.model", "lithium", "battery.model"),
    ("insight2000", "control.strategy", "greedy", "control.strategy"),
    ("thesis", "control.assist_min_throtle", 0.5, "control.assist_min_throtle"),
    ("insight2000", "battery.soc_initial", 1.5, "battery.soc_initial"),
    ("thesis", "battery.soc_initial", 1.5, "battery.soc_initial"),
    ("insight2000", "control.soc_low", -0.1, "control.soc_low"),
    ("insight2000", "chassis.mass_kg", "1000", "chassis.mass_kg"),
    ("insight2000", "chassis.drag_coefficient", True, "chassis.drag_coefficient"),
], ids=lambda x: x if isinstance(x, str) else None)
def test_bad_key_or_value_names_file_and_field(tmp_path: Path, vehicle: str, dotted: str, value, field: str) -> None:
    """Unknown/misspelt keys, out-of-range values, wrong types, unknown model tags, missing keys."""
    path = write_vehicle(tmp_path, edit(spec(vehicle), dotted, value))
    message = expect_error(path, f": {field}: expected ")
    if value is not DELETE and isinstance(value, str) and dotted.endswith(("model", "strategy")):
        assert repr(value) in message  # the rejected tag is shown


@pytest.mark.parametrize("vehicle", ["thesis", "insight2000"])
def test_soc_initial_above_one_is_rejected(tmp_path: Path, vehicle: str) -> None:
    """soc_initial 1.5: rejected, the message names the section, the key and the value."""
    path = write_vehicle(tmp_path, edit(spec(vehicle), "battery.soc_initial", 1.5))
    expect_error(path, ": battery.", "soc_initial: expected less than or equal to 1, got 1.5")


def test_unknown_model_tag_message_names_the_tag_key(tmp_path: Path) -> None:
    """The union's tag key (model / strategy) and the allowed tags appear in the message."""
    path = write_vehicle(tmp_path, edit(spec("insight2000"), "battery.model", "lithium"))
    expect_error(path, "battery.model", "'constant_voltage'", "'internal_resistance'")
    path = write_vehicle(tmp_path, edit(spec("insight2000"), "control.strategy", "greedy"))
    expect_error(path, "control.strategy", "'thesis_rules'", "'honda_ima'")


@pytest.mark.parametrize("speeds", [[24.0, 20.0, 64.0, 75.0], [24.0, 40.0, 64.0], [24.0, 24.0, 64.0, 75.0]])
def test_inconsistent_upshift_speeds(tmp_path: Path, speeds: list[float]) -> None:
    """One increasing upshift speed per gear change, else transmission: ... upshift_speeds_kmh ..."""
    path = write_vehicle(tmp_path, edit(spec("insight2000"), "transmission.upshift_speeds_kmh", speeds))
    expect_error(path, ": transmission: expected ", "upshift_speeds_kmh")


def test_infinite_value_is_rejected(tmp_path: Path) -> None:
    """Python's json reads the non-standard literal Infinity; a physical parameter must stay finite."""
    text = json.dumps(spec("insight2000")).replace('"wheel_inertia_kg_m2": 3.10388', '"wheel_inertia_kg_m2": Infinity')
    path = write_vehicle(tmp_path, text)
    expect_error(path, ": chassis.wheel_inertia_kg_m2: expected ")


@pytest.mark.parametrize("text", ['{"name": "x",', "", "[1, 2]", '{"name": "x"} trailing'])
def test_malformed_json(tmp_path: Path, text: str) -> None:
    """Not JSON, or JSON that is not an object: one line naming the file."""
    message = expect_error(write_vehicle(tmp_path, text), ": expected ")
    assert "Traceback" not in message


def test_missing_file(tmp_path: Path) -> None:
    expect_error(tmp_path / "absent.json", ": file: expected an existing vehicle JSON file")


def test_unknown_shipped_name() -> None:
    """A bare name must be one of the shipped vehicles; the message lists them."""
    with pytest.raises(InputError) as caught:
        load_vehicle("prius")
    assert str(caught.value).startswith("prius: vehicle: expected one of advisor_small_conventional, "
                                        "advisor_small_series, fusion2012, insight2000, leaf2016, prius_jpn, "
                                        "thesis, volt2016")


@pytest.mark.parametrize("key", ["engine.fuel_map_file", "engine.torque_curves_file", "motor.efficiency_map_file",
                                 "battery.table_file", "transmission.efficiency_map_file"])
def test_missing_table_file(tmp_path: Path, key: str) -> None:
    """A table found neither beside the file nor among the shipped ones: names the key and the table."""
    path = write_vehicle(tmp_path, edit(spec("insight2000"), key, "no_such_table.csv"))
    expect_error(path, f": {key}: expected an existing table file", "no_such_table.csv")


def bad_table(tmp_path: Path, shipped: str, transform) -> Path:
    lines = (DATA / shipped).read_text(encoding="utf-8").splitlines()
    path = tmp_path / f"bad_{shipped}"
    path.write_text("\n".join(transform(lines)) + "\n", encoding="utf-8")
    return path


def replace_cell(lines: list[str], line: int, column: int, value: str) -> list[str]:
    cells = lines[line - 1].split(",")
    cells[column] = value
    return lines[: line - 1] + [",".join(cells)] + lines[line:]


@pytest.mark.parametrize("key, shipped, transform, fragment", [
    ("engine.fuel_map_file", "insight_engine_fuel_map.csv",
     lambda ls: [ls[0].replace("fuel_rate_g_s", "fuel_gps")] + ls[1:], ": fuel_rate_g_s: expected a column named"),
    ("engine.fuel_map_file", "insight_engine_fuel_map.csv",
     lambda ls: replace_cell(ls, 4, 3, "abc"), ": fuel_rate_g_s (line 4): expected a finite number, got 'abc'"),
    ("engine.fuel_map_file", "insight_engine_fuel_map.csv",
     lambda ls: ls[:5] + ls[6:], ": fuel_rate_g_s: expected a value at every"),
    ("battery.table_file", "insight_battery_module.csv",
     lambda ls: [",".join(row.split(",")[:3]) for row in ls],
     ": r_charge_module_ohm: expected a column named"),
    ("battery.table_file", "insight_battery_module.csv",
     lambda ls: replace_cell(ls, 3, 1, "nan"), ": voc_module_V (line 3): expected a finite number"),
    ("battery.table_file", "insight_battery_module.csv",
     lambda ls: [ls[0], ls[2], ls[1]] + ls[3:], ": soc: expected at least two strictly increasing values"),
    ("engine.torque_curves_file", "insight_engine_torque_limits.csv",
     lambda ls: replace_cell(ls, 2, 3, "6.9856"), ": closed_throttle_torque_Nm_derived: expected values ≤ 0"),
    ("motor.efficiency_map_file", "insight_motor_efficiency_map.csv",
     lambda ls: replace_cell(ls, 2, 3, "54.17"), ": efficiency: expected values in (0, 1]"),
    ("transmission.efficiency_map_file", "insight_transmission_efficiency_map.csv",
     lambda ls: [row for row in ls if not row.startswith("5,")], ": gear: expected one page per gear (5), got 4"),
    ("engine.fuel_map_file", "insight_engine_fuel_map.csv", lambda ls: [], ": file: expected a readable CSV"),
], ids=["fuel-column", "fuel-non-numeric", "fuel-hole", "battery-column", "battery-nan", "battery-order",
        "positive-closed-throttle", "motor-percent", "gearbox-pages", "empty"])
def test_bad_table_names_the_table_and_column(tmp_path: Path, key: str, shipped: str, transform, fragment: str) -> None:
    """Table errors name the CSV (not the vehicle file) and the column, with the line when known."""
    table = bad_table(tmp_path, shipped, transform)
    path = write_vehicle(tmp_path, edit(spec("insight2000"), key, table.name))
    with pytest.raises(InputError) as caught:
        load_vehicle(path)
    message = str(caught.value)
    assert "\n" not in message
    assert message.startswith(str(table)) and fragment in message, message


@pytest.mark.parametrize(("vehicle", "shipped"), [("insight2000", "insight_engine_torque_limits.csv"),
                                                 ("prius_jpn", "prius_jpn_engine_torque_limits.csv")])
@pytest.mark.parametrize("name", tables.CLOSED_THROTTLE)
def test_closed_throttle_torque_by_either_name(tmp_path: Path, vehicle: str, shipped: str, name: str) -> None:
    """A torque-curve file may name its closed-throttle torque as a user would, or as the shipped
    tables do (``tables.CLOSED_THROTTLE``): the kinds had each asked for one of the two."""
    renamed = bad_table(tmp_path, shipped, lambda ls: [",".join(name if c.startswith("closed_throttle") else c
                                                                for c in ls[0].split(","))] + ls[1:])
    path = write_vehicle(tmp_path, edit(spec(vehicle), "engine.torque_curves_file", renamed.name))
    read, shipped_maps = load_vehicle(path).maps, load_vehicle(vehicle).maps
    assert all(np.array_equal(a, b, equal_nan=True) for a, b in zip(read, shipped_maps, strict=True))


def test_negative_battery_resistance_is_rejected(tmp_path: Path) -> None:
    """A negative internal resistance is unphysical (it would remove the battery power limits)."""
    table = bad_table(tmp_path, "insight_battery_module.csv", lambda ls: replace_cell(ls, 3, 2, "-0.0338"))
    path = write_vehicle(tmp_path, edit(spec("insight2000"), "battery.table_file", table.name))
    with pytest.raises(InputError, match="r_discharge_module_ohm"):
        load_vehicle(path)


def test_misspelt_key_is_reported_with_the_key_it_was_meant_to_be(tmp_path: Path) -> None:
    """Renaming mass_kg to mass_kgg: the unknown key comes first, with the close match suggested."""
    data = spec("insight2000")
    data["chassis"]["mass_kgg"] = data["chassis"].pop("mass_kg")
    expect_error(write_vehicle(tmp_path, data), ": chassis.mass_kgg: expected no such key", "did you mean 'mass_kg'")
