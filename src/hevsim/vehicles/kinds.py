"""Building each topology's parameter record and maps from its validated vehicle file. One
table per kind (``SLOTS``) says where each schema value goes: the loader and the batch both
read it."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..components import vehicle
from ..components.interpolation import grid
from ..errors import InputError
from ..components.engine import best_efficiency_line
from ..powertrains import TOPOLOGIES, bev, conventional, ima_hybrid, power_split, series
from ..powertrains.declaration import CHASSIS
from ..units import J_PER_KWH, MPS_PER_KMH, MPS_PER_MPH
from . import split_tables, tables
from .loader import DEFAULT_AMBIENT_C, battery_tables, value_at
from .schema import (BevSpec, Chassis, ConstantVoltageBattery, ConventionalSpec, EfficiencyCurveEngine, FuelMapEngine,
                     BrakeBlending, LumpedTransmission, MapMachine, Motor, PowerCurveMachine, PowerFollower,
                     PowerSplitSpec, SeriesSpec, SpeedBlending, TractionInternalResistanceBattery, VehicleBase,
                     VehicleSpec)

Table = Callable[[str, str], Path]  # (the key naming the file, its name) -> its path


@dataclass(frozen=True)
class Slot:
    """Where a schema value goes in a topology's parameter vector: the entries it sets, and the
    factor from the schema's unit to SI. ``relative``: stored as the ratio to the vehicle's own
    value (the final drive, whose value is already inside the vehicle's overall gear ratios)."""

    entries: tuple
    to_si: float = 1.0
    relative: bool = False

UNUSED_GRID = grid([0.0, 1.0])
UNUSED_CURVE = np.ones(2)
UNUSED_MAP = np.ones((2, 2))
GENERATING = "max_generating_torque_Nm"  # a torque-limit file's optional column


def slots(enum, paths: dict[str, str | tuple[str, ...]], relative: tuple[str, ...] = (),
          to_si: dict[str, float] | None = None) -> dict[str, Slot]:
    """Schema path -> the slots of ``enum`` (a topology's P) its value goes to: the chassis's
    keys, then ``paths``; ``relative`` ones are stored as a ratio to the vehicle's own value."""
    named = {**{f"chassis.{name}": name for name in CHASSIS if name in Chassis.model_fields}, **paths}
    return {path: Slot(tuple(enum[name.upper()] for name in ((names,) if isinstance(names, str) else names)),
                       (to_si or {}).get(path, 1.0), path in relative)
            for path, names in named.items()}


CRANK_PATHS = {  # the crank drivetrain's keys (a conventional car's and a parallel hybrid's)
    "engine.idle_speed_rad_s": "engine_idle_speed_rad_s", "engine.launch_speed_rad_s": "engine_launch_speed_rad_s",
    "engine.max_speed_rad_s": "engine_max_speed_rad_s", "engine.rev_rate_rad_s2": "engine_rev_rate_rad_s2",
    "engine.fuel_lhv_j_per_g": "fuel_lhv_j_per_g", "transmission.final_drive_ratio": "final_drive_scale",
    "transmission.min_time_in_gear_s": "min_time_in_gear_s"}
WARM_UP_PATHS = {  # its engine's warm-up model (crank.warm_up)
    "engine.thermal.heat_capacity_j_per_k": "engine_heat_capacity_j_per_k",
    "engine.thermal.conductance_to_ambient_w_per_k": "engine_conductance_w_per_k",
    "engine.thermal.exhaust_fraction_of_waste_heat_at_low_speed": "exhaust_fraction_at_low_speed",
    "engine.thermal.exhaust_fraction_of_waste_heat_at_high_speed": "exhaust_fraction_at_high_speed",
    "engine.thermal.thermostat_c": ("thermostat_c", "engine_temperature_initial_c"),  # starts warm
    "engine.thermal.cold_efficiency_offset_c": "cold_efficiency_offset_c",
    "engine.thermal.cold_efficiency_lag_k": "cold_efficiency_lag_k",
    "engine.thermal.cold_efficiency_minimum": "cold_efficiency_minimum"}


# Every schema value of each kind that a batch can vary, and where the loader puts it.
SLOTS = {
    "conventional": slots(conventional.P, {
        **CRANK_PATHS, **WARM_UP_PATHS, "engine.inertia_kg_m2": "crank_inertia_kg_m2",
        "engine.max_power_w": "engine_max_power_w", "transmission.efficiency": "drivetrain_efficiency",
        "accessory.mechanical_load_w": "accessory_mechanical_w"},
        relative=("transmission.final_drive_ratio",)),
    "ima_parallel": slots(ima_hybrid.P, {
        **CRANK_PATHS, "motor.torque_scale": "motor_torque_scale", "battery.capacity_ah": "battery_capacity_ah",
        "battery.soc_initial": "soc_initial", "battery.coulombic_efficiency": "battery_coulombic_efficiency",
        "battery.min_voltage_v": "battery_min_voltage_v", "battery.max_voltage_v": "battery_max_voltage_v",
        "accessory.electrical_load_w": "accessory_electrical_w", "control.soc_low": "soc_low",
        "control.soc_high": "soc_high", "control.engine_min_on_s": "engine_min_on_s",
        "control.engine_min_off_s": "engine_min_off_s", "control.engine_rated_power_w": "engine_rated_power_w",
        "control.motor_rated_power_w": "motor_rated_power_w", "control.assist_min_throttle": "assist_min_throttle",
        "control.regen_min_speed_kmh": "regen_min_speed_mps", "control.regen_min_speed_mph": "regen_min_speed_mps",
        "control.regen_min_brake": "regen_min_brake",
        "control.assist_driveline_torque_threshold_nm": "assist_torque_threshold_nm",
        "control.assist_min_fraction_of_motor_torque": "assist_min_fraction", "control.assist_slope": "assist_slope",
        "control.assist_max_fraction_of_motor_torque": "assist_max_fraction",
        "control.regen_driveline_torque_threshold_nm": "regen_torque_threshold_nm",
        "control.regen_slope": "regen_slope", "control.regen_max_fraction_of_motor_torque": "regen_max_fraction",
        "control.engine_off_below_speed_mps": "engine_off_below_speed_mps",
        "control.charge_below_soc": "charge_below_soc", "control.charge_torque_per_soc_nm": "charge_torque_per_soc_nm",
        "control.engine_warm_fraction_of_thermostat": "warm_fraction_of_thermostat",
        "control.full_assist_above_engine_load": "full_assist_above_engine_load",
        "control.assist_min_acceleration_mps2": "assist_min_acceleration_mps2",
        "accessory.mechanical_load_w": "accessory_mechanical_w", **WARM_UP_PATHS,
    }, relative=("transmission.final_drive_ratio",),
        to_si={"control.regen_min_speed_kmh": MPS_PER_KMH, "control.regen_min_speed_mph": MPS_PER_MPH}),
    "bev": slots(bev.P, {
        "machine.max_power_w": "machine_max_power_w", "machine.max_torque_nm": "machine_max_torque_nm",
        "machine.torque_scale": "machine_torque_scale",
        "machine.rotor_inertia_kg_m2": "machine_inertia_kg_m2", "battery.capacity_kwh": "battery_capacity_j",
        "battery.capacity_ah": "battery_capacity_ah", "battery.efficiency_one_way": "battery_efficiency_one_way",
        "battery.coulombic_efficiency": "battery_coulombic_efficiency", "battery.min_voltage_v": "battery_min_voltage_v",
        "battery.max_voltage_v": "battery_max_voltage_v", "battery.max_power_w": "battery_max_power_w",
        "battery.soc_min": "soc_min", "battery.soc_max": "soc_max", "battery.soc_initial": "soc_initial",
        "reduction.ratio": "reduction_ratio", "reduction.efficiency": "reduction_efficiency",
        "brakes.regen_max_share": "regen_max_share", "brakes.regen_fade_a": "regen_fade_a",
        "brakes.regen_fade_b_per_mph": "regen_fade_b_per_mph", "accessory.electrical_load_w": "accessory_electrical_w",
        "charger.efficiency": "charger_efficiency",
    }, to_si={"battery.capacity_kwh": J_PER_KWH}),
    "series": slots(series.P, {
        "reduction.ratio": "reduction_ratio", "machine.torque_scale": "machine_torque_scale",
        "machine.rotor_inertia_kg_m2": "machine_inertia_kg_m2", "generator.efficiency": "generator_efficiency",
        "generator.max_power_w": "generator_max_power_w", "engine.max_speed_rad_s": "engine_max_speed_rad_s",
        "engine.crank_speed_rad_s": "engine_crank_speed_rad_s", "engine.inertia_kg_m2": "engine_inertia_kg_m2",
        "engine.rev_rate_rad_s2": "engine_rev_rate_rad_s2", "engine.fuel_lhv_j_per_g": "fuel_lhv_j_per_g",
        "battery.capacity_ah": "battery_capacity_ah", "battery.coulombic_efficiency": "battery_coulombic_efficiency",
        "battery.min_voltage_v": "battery_min_voltage_v", "battery.max_voltage_v": "battery_max_voltage_v",
        "battery.max_power_w": "battery_max_power_w", "battery.soc_min": "soc_min", "battery.soc_max": "soc_max",
        "battery.soc_initial": "soc_initial", "accessory.electrical_load_w": "accessory_electrical_w",
        "control.soc_low": "soc_low", "control.soc_high": "soc_high",
        "control.engine_min_on_s": "engine_min_on_s", "control.engine_min_off_s": "engine_min_off_s",
        "control.genset_power_w": ("genset_min_power_w", "genset_max_power_w"),  # the thermostat's one power
        "control.genset_min_power_w": "genset_min_power_w", "control.genset_max_power_w": "genset_max_power_w",
        "control.charge_power_w": "charge_power_w", "engine.max_power_w": "engine_max_power_w",
        "machine.max_power_w": "machine_max_power_w", "machine.max_torque_nm": "machine_max_torque_nm",
        "battery.efficiency_one_way": "battery_efficiency_one_way",
        "battery.capacity_kwh": "battery_capacity_j", "brakes.regen_max_share": "regen_max_share",
        "brakes.regen_fade_a": "regen_fade_a", "brakes.regen_fade_b_per_mph": "regen_fade_b_per_mph",
        "charger.efficiency": "charger_efficiency",
    }, to_si={"battery.capacity_kwh": J_PER_KWH}),
    "power_split": slots(power_split.P, {
        "planetary.sun_teeth": "sun_teeth", "planetary.ring_teeth": "ring_teeth",
        "planetary.final_drive_ratio": "final_drive_ratio", "planetary.final_drive_efficiency": "final_drive_efficiency",
        "engine.idle_speed_rad_s": "engine_idle_speed_rad_s", "engine.max_speed_rad_s": "engine_max_speed_rad_s",
        "engine.inertia_kg_m2": "engine_inertia_kg_m2", "engine.rev_rate_rad_s2": "engine_rev_rate_rad_s2",
        "engine.fuel_lhv_j_per_g": "fuel_lhv_j_per_g", "generator.rotor_inertia_kg_m2": "generator_inertia_kg_m2",
        "generator.max_speed_rad_s": "generator_max_speed_rad_s", "motor.rotor_inertia_kg_m2": "motor_inertia_kg_m2",
        "motor.max_speed_rad_s": "motor_max_speed_rad_s",
        "battery.capacity_ah": "battery_capacity_ah", "battery.coulombic_efficiency": "battery_coulombic_efficiency",
        "battery.min_voltage_v": "battery_min_voltage_v", "battery.max_voltage_v": "battery_max_voltage_v",
        "battery.soc_min": "soc_min", "battery.soc_max": "soc_max", "battery.soc_initial": "soc_initial",
        "accessory.electrical_load_w": "accessory_electrical_w",
        **{f"control.{name}": name for name in power_split.TOYOTA_RULES}}),
}


def record(kind: str, enum, spec: VehicleBase, flags: dict[str, float]) -> np.ndarray:
    """The topology's parameter vector: every value of ``SLOTS[kind]`` the file has, in SI, a
    coast-down's road load in the chassis slots, then the model choices (``flags``, by slot
    name) that no key holds as a number."""
    p = np.zeros(len(enum))
    for path, slot in SLOTS[kind].items():
        value = value_at(spec, path)
        if value is not None:
            p[list(slot.entries)] = 1.0 if slot.relative else value * slot.to_si
    for name, value in road_load_slots(spec.chassis).items():
        p[enum[name.upper()]] = value
    for name, value in flags.items():
        p[enum[name.upper()]] = value
    return p


def road_load_slots(chassis: Chassis) -> dict[str, float]:
    """The chassis slots a coast-down's coefficients fill (``vehicle.coast_down_slots``); none for
    the physical form, whose keys fill them and whose B slot stays 0."""
    if chassis.coast_down is None:
        return {}
    return vehicle.coast_down_slots(*chassis.coast_down.in_si(), chassis.mass_kg, chassis.gravity_m_s2,
                                    chassis.air_density_kg_m3)


def efficiency_curve(path: Path, least_peak: float = tables.MIN_PEAK_MACHINE_EFFICIENCY) -> tuple[np.ndarray,
                                                                                                    np.ndarray]:
    """An efficiency against the fraction of maximum power: ``power_fraction``, ``efficiency``,
    peaking at ``least_peak`` at least (a machine's by default: a curve in per cent, or scaled by
    0.01, had run a Fusion at 686 L/100 km)."""
    fraction, efficiency = tables.curve(path, "power_fraction", ("efficiency",))
    tables.require(path, "power_fraction", fraction, "values in [0, 1]", (fraction >= 0.0) & (fraction <= 1.0))
    tables.axis_covers(path, "power_fraction", fraction, 0.0, 1.0, "no power to full power, where the model reads it")
    tables.require(path, "efficiency", efficiency, "values in (0, 1]", (efficiency > 0.0) & (efficiency <= 1.0))
    if np.max(efficiency) < least_peak:
        raise InputError(path, "efficiency", f"a curve whose best efficiency is at least {least_peak:.0%} "
                                             "(a fraction of 1)", float(np.max(efficiency)))
    return grid(fraction), efficiency


def engine_efficiency_curve(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """An engine's ``efficiency_curve``, no better than any combustion engine (``tables.MAX_BRAKE_EFFICIENCY``)
    and at best as good as a map's (``tables.MIN_PEAK_BRAKE_EFFICIENCY``)."""
    fraction, efficiency = efficiency_curve(path, tables.MIN_PEAK_BRAKE_EFFICIENCY)
    tables.require(path, "efficiency", efficiency, f"brake efficiencies of at most {tables.MAX_BRAKE_EFFICIENCY:.0%}",
                   efficiency <= tables.MAX_BRAKE_EFFICIENCY)
    return fraction, efficiency


def engine_tables(engine: FuelMapEngine, table: Table) -> tuple[np.ndarray, ...]:
    """Torque curves and fuel map of an engine on its map (the IMA hybrid's file layout)."""
    curves = table("engine.torque_curves_file", engine.torque_curves_file)
    closed_column = tables.closed_throttle_column(curves)
    speed, full_load, closed = tables.curve(curves, "speed_rad_s", ("max_torque_Nm", closed_column))
    tables.require(curves, closed_column, closed, "values ≤ 0 (a drag torque)", closed <= 0.0)
    tables.require(curves, "max_torque_Nm", full_load, "values ≥ 0", full_load >= 0.0)
    fuel_file = table("engine.fuel_map_file", engine.fuel_map_file)
    fuel_speed, fuel_torque, fuel = tables.grid_map(fuel_file, "speed_rad_s", "torque_Nm", "fuel_rate_g_s")
    tables.require(fuel_file, "fuel_rate_g_s", fuel, "values ≥ 0", fuel >= 0.0)
    tables.plausible_fuel_map(fuel_file, fuel_speed, fuel_torque, fuel, engine.fuel_lhv_j_per_g)
    tables.fuel_map_reaches_full_load(fuel_file, fuel_torque, full_load)
    return grid(speed), full_load, closed, grid(fuel_speed), grid(fuel_torque), fuel


def gearbox(spec: ConventionalSpec, table: Table) -> tuple[np.ndarray, ...]:
    t = spec.transmission
    if isinstance(t, LumpedTransmission):
        speed, torque, loss = tables.constant_gearbox_loss(1.0, 1)
        return np.ones(1), np.zeros(0), np.zeros(0), grid(speed), grid(torque), loss
    if t.efficiency is not None:
        speed, torque, loss = tables.constant_gearbox_loss(t.efficiency, len(t.gear_ratios))
    else:
        path = table("transmission.efficiency_map_file", t.efficiency_map_file)
        speed, torque, efficiency = tables.grid_map(path, "output_speed_rad_s", "output_torque_Nm", "efficiency",
                                                    by="gear")
        tables.require(path, "efficiency", efficiency, "values in [0, 1]", (efficiency >= 0.0) & (efficiency <= 1.0))
        if efficiency.shape[0] != len(t.gear_ratios):
            raise InputError(path, "gear", f"one page per gear ({len(t.gear_ratios)})", efficiency.shape[0])
        torque, loss = tables.extended_in_torque(torque, tables.gearbox_loss_from_efficiency(torque, efficiency, path))
    ratios = np.asarray(t.gear_ratios) * t.final_drive_ratio
    upshift = np.asarray(t.upshift_speeds_kmh) * MPS_PER_KMH
    # NaN: none in the file, the default worked out as the car drives (crank.downshift_speed_mps)
    downshift = np.asarray(t.downshift_speeds_kmh) * MPS_PER_KMH if t.downshift_speeds_kmh is not None else \
        np.full(upshift.size, np.nan)
    return ratios, upshift, downshift, grid(speed), grid(torque), loss


def build_conventional(spec: ConventionalSpec, table: Table) -> tuple[np.ndarray, conventional.Maps]:
    e = spec.engine
    ratios, upshift, downshift, gear_speed, gear_torque, gear_loss = gearbox(spec, table)
    if isinstance(e, EfficiencyCurveEngine):
        fraction, efficiency = engine_efficiency_curve(table("engine.efficiency_file", e.efficiency_file))
        engine_maps = (UNUSED_GRID, UNUSED_CURVE, -UNUSED_CURVE, UNUSED_GRID, UNUSED_GRID, UNUSED_MAP)
        flags = {"lumped": 1.0}
    else:
        fraction, efficiency = UNUSED_GRID, UNUSED_CURVE
        engine_maps = engine_tables(e, table)
        flags = {"drivetrain_efficiency": 1.0}
    p = record("conventional", conventional.P, spec, {**flags, **warm_up_flags(e)})
    maps = conventional.Maps(*engine_maps, ratios, upshift, downshift, gear_speed, gear_torque, gear_loss, fraction, efficiency)
    return p, maps


def machine_tables(machine: MapMachine | Motor, table: Table, key: str = "machine") -> tuple[np.ndarray, ...]:
    """The torque curve and efficiency map of a machine under ``key`` (``machine``, ``motor``)."""
    limits = table(f"{key}.torque_limits_file", machine.torque_limits_file)
    limit_speed, max_torque = tables.curve(limits, "speed_rad_s", ("max_motoring_torque_Nm",))
    tables.require(limits, "max_motoring_torque_Nm", max_torque, "values ≥ 0", max_torque >= 0.0)
    mirrored_generating_limit(limits, max_torque)
    path = table(f"{key}.efficiency_map_file", machine.efficiency_map_file)
    speed, torque, efficiency = tables.grid_map(path, "speed_rad_s", "torque_Nm", "efficiency")
    tables.plausible_machine_map(path, efficiency)
    return grid(limit_speed), max_torque, grid(speed), grid(torque), efficiency


def mirrored_generating_limit(path: Path, max_torque: np.ndarray) -> None:
    """A torque-limit file's optional ``max_generating_torque_Nm``: hevsim's machines generate
    up to the torque they motor at, so a column that says otherwise is refused, not ignored."""
    if GENERATING not in tables.read_table(path, ()).columns:
        return
    speed, generating = tables.curve(path, "speed_rad_s", (GENERATING,))
    unlike = np.flatnonzero(~np.isclose(generating, -max_torque, rtol=1e-6, atol=1e-6))
    if unlike.size:
        k = int(unlike[0])
        raise InputError(path, f"{GENERATING} at {speed[k]:g} rad/s", f"the motoring limit's mirror, "
                         f"{-max_torque[k]:.9g} N·m (a machine here generates up to the torque it motors at)",
                         float(generating[k]))


def build_bev(spec: BevSpec, table: Table) -> tuple[np.ndarray, bev.Maps]:
    m, b = spec.machine, spec.battery
    if isinstance(m, MapMachine):
        machine_maps = machine_tables(m, table)
        fraction, efficiency = UNUSED_GRID, UNUSED_CURVE
    else:
        machine_maps = (UNUSED_GRID, UNUSED_CURVE, UNUSED_GRID, UNUSED_GRID, UNUSED_MAP)
        fraction, efficiency = efficiency_curve(table("machine.efficiency_file", m.efficiency_file))
    if isinstance(b, TractionInternalResistanceBattery):
        battery_maps = battery_curves(spec, table)
    else:
        battery_maps = (UNUSED_GRID, UNUSED_CURVE, UNUSED_CURVE, UNUSED_CURVE)
    p = record("bev", bev.P, spec, {**machine_torque_flag(m),
                                    "power_curve_machine": float(not isinstance(m, MapMachine)),
                                    "internal_resistance_battery": float(isinstance(b, TractionInternalResistanceBattery))})
    return p, bev.Maps(*machine_maps, fraction, efficiency, *battery_maps)


def build_ima_parallel(spec: VehicleSpec, table: Table) -> tuple[np.ndarray, ima_hybrid.Maps]:
    """The IMA hybrid: the crank's tables, the motor's, the battery's (the thesis's constant
    144 V battery is one with a flat Voc, no resistance, no losses and no voltage window)."""
    ratios, upshift, downshift, gear_speed, gear_torque, gear_loss = gearbox(spec, table)
    flags = {"crank_inertia_kg_m2": spec.engine.inertia_kg_m2 + spec.motor.rotor_inertia_kg_m2,
             "idle_stop_allowed": float(getattr(spec.control, "climate_control", "off") != "auto"),
             **warm_up_flags(spec.engine)}
    if isinstance(spec.battery, ConstantVoltageBattery):
        flags.update(battery_coulombic_efficiency=1.0, battery_min_voltage_v=0.0, battery_max_voltage_v=np.inf)
    p = record("ima_parallel", ima_hybrid.P, spec, flags)
    maps = ima_hybrid.Maps(*engine_tables(spec.engine, table), ratios, upshift, downshift, gear_speed, gear_torque,
                           gear_loss, *machine_tables(spec.motor, table, "motor"), *battery_curves(spec, table))
    return p, maps


def machine_torque_flag(machine: MapMachine | PowerCurveMachine) -> dict[str, float]:
    """No torque limit for a power-curve machine whose file gives none (a map machine has its torque curve)."""
    return {"machine_max_torque_nm": np.inf} if getattr(machine, "max_torque_nm", None) is None else {}


def warm_up_flags(engine) -> dict[str, float]:
    """Whether the engine has a warm-up model, and the test cell's air around it."""
    return {"thermal_model": float(engine.thermal is not None), "ambient_c": DEFAULT_AMBIENT_C}


def battery_curves(spec: VehicleBase, table: Table) -> tuple[np.ndarray, ...]:
    """Voc(SOC) and the two resistances, on the SOC grid."""
    soc, voc, r_discharge, r_charge = battery_tables(spec, table)
    return grid(soc), voc, r_discharge, r_charge


def reduction_loss(spec: SeriesSpec, table: Table) -> tuple[np.ndarray, ...]:
    """A single reduction's loss-torque map [1, speed, torque] at the wheel side, from its constant
    efficiency or its efficiency map (``tables.gearbox_loss_from_efficiency``), on its grids."""
    r = spec.reduction
    if r.efficiency is not None:
        speed, torque, loss = tables.constant_gearbox_loss(r.efficiency, 1)
        return grid(speed), grid(torque), loss
    path = table("reduction.efficiency_map_file", r.efficiency_map_file)
    speed, torque, efficiency = tables.grid_map(path, "output_speed_rad_s", "output_torque_Nm", "efficiency", by="gear")
    tables.require(path, "efficiency", efficiency, "values in [0, 1]", (efficiency >= 0.0) & (efficiency <= 1.0))
    if efficiency.shape[0] != 1:
        raise InputError(path, "gear", "one gear (a single reduction)", efficiency.shape[0])
    torque, loss = tables.extended_in_torque(torque, tables.gearbox_loss_from_efficiency(torque, efficiency, path))
    return grid(speed), grid(torque), loss


def build_series(spec: SeriesSpec, table: Table) -> tuple[np.ndarray, series.Maps]:
    """The series hybrid: the machine's tables, the engine's with its best-efficiency line
    (computed here, once), the reduction's loss map, the braking share, the battery's curves;
    FASTSim's descriptions (efficiency against power for the engine and the machine, a
    constant-efficiency battery, its blending curve) where the file gives those instead."""
    e, m, b = spec.engine, spec.machine, spec.battery
    flags = {**machine_torque_flag(m), "power_curve_engine": float(isinstance(e, EfficiencyCurveEngine)),
             "power_curve_machine": float(not isinstance(m, MapMachine)),
             "internal_resistance_battery": float(isinstance(b, TractionInternalResistanceBattery)),
             "fade_blending": float(isinstance(spec.brakes, BrakeBlending))}
    if not isinstance(spec.control, PowerFollower):
        flags["charge_power_w"] = 0.0
    if isinstance(e, EfficiencyCurveEngine):
        engine_maps = (UNUSED_GRID, UNUSED_CURVE, -UNUSED_CURVE, UNUSED_GRID, UNUSED_GRID, UNUSED_MAP)
        line = (UNUSED_GRID, UNUSED_CURVE)
        fraction, efficiency = engine_efficiency_curve(table("engine.efficiency_file", e.efficiency_file))
    else:
        engine_maps = engine_tables(e, table)
        curve_speed, full_load, _, fuel_speed, fuel_torque, fuel = engine_maps
        line_power, line_speed = best_efficiency_line(fuel_speed, fuel_torque, fuel, curve_speed, full_load,
                                                      e.max_speed_rad_s)
        line = (grid(line_power), line_speed)
        fraction, efficiency = UNUSED_GRID, UNUSED_CURVE
    if isinstance(m, MapMachine):
        machine_maps, machine_curve = machine_tables(m, table), (UNUSED_GRID, UNUSED_CURVE)
    else:
        machine_maps = (UNUSED_GRID, UNUSED_CURVE, UNUSED_GRID, UNUSED_GRID, UNUSED_MAP)
        machine_curve = efficiency_curve(table("machine.efficiency_file", m.efficiency_file))
    battery_maps = battery_curves(spec, table) if isinstance(b, TractionInternalResistanceBattery) \
        else (UNUSED_GRID, UNUSED_CURVE, UNUSED_CURVE, UNUSED_CURVE)
    blending = (grid(spec.brakes.regen_speed_mps), np.asarray(spec.brakes.regen_share, dtype=float)) \
        if isinstance(spec.brakes, SpeedBlending) else (UNUSED_GRID, UNUSED_CURVE)
    p = record("series", series.P, spec, flags)
    maps = series.Maps(*machine_maps, *engine_maps, *line, *reduction_loss(spec, table), *blending, *battery_maps,
                       fraction, efficiency, *machine_curve)
    return p, maps


def build_power_split(spec: PowerSplitSpec, table: Table) -> tuple[np.ndarray, power_split.Maps]:
    """The power split: the engine's curves, its fuel map masked to its torque curve and its
    best-efficiency line (``split_tables``), both machines' curves and maps, the battery's."""
    e = spec.engine
    speed, full_load, closed = split_tables.engine_curves(table("engine.torque_curves_file", e.torque_curves_file))
    fuel_file = table("engine.fuel_map_file", e.fuel_map_file)
    fuel_speed, fuel_torque, fuel = split_tables.masked_fuel_map(fuel_file, speed, full_load, e.fuel_lhv_j_per_g)
    tables.fuel_map_reaches_full_load(fuel_file, fuel_torque, full_load)
    line_power, line_speed = split_tables.best_efficiency_line(speed, full_load, fuel_speed, fuel_torque, fuel,
                                                               e.idle_speed_rad_s, e.max_speed_rad_s)
    g = spec.generator
    generator = (*split_tables.torque_curve(table("generator.torque_limits_file", g.torque_limits_file)),
                 *split_tables.efficiency_map(table("generator.efficiency_map_file", g.efficiency_map_file)))
    brakes = spec.brakes
    p = record("power_split", power_split.P, spec, {})
    maps = power_split.Maps(grid(speed), full_load, closed, grid(fuel_speed), grid(fuel_torque), fuel,
                            grid(line_power), line_speed, *generator, *machine_tables(spec.motor, table, "motor"),
                            *battery_curves(spec, table), grid(brakes.regen_share_speeds_mps),
                            np.asarray(brakes.regen_shares, dtype=float))
    return p, maps


BUILDERS = {"conventional": build_conventional, "bev": build_bev, "ima_parallel": build_ima_parallel,
            "series": build_series, "power_split": build_power_split}
# Values that shape a table made when the vehicle is loaded (the engine's best-efficiency line,
# drawn up to its governed speed, from its idle in the power split): a batch changing only their
# parameter slot would run a car of other tables (a series engine governed at 300 rad/s had fired
# up to 572 along its old line, 4.7 g on US06 against its file's 298 g).
SHAPE_TABLES = {"series": ("engine.max_speed_rad_s",),
                "power_split": ("engine.idle_speed_rad_s", "engine.max_speed_rad_s")}


def shaping_tables(vehicle) -> tuple[str, ...]:
    """The ``SHAPE_TABLES`` of the vehicle's kind; and a manual gearbox's constant efficiency,
    which becomes its loss map when it is loaded (only a lumped drivetrain reads it as a value:
    a batch of the small conventional car at 0.9 and 0.8 had run both at the file's)."""
    fixed = SHAPE_TABLES.get(vehicle.kind, ())
    if vehicle.kind == "conventional" and not isinstance(vehicle.spec.transmission, LumpedTransmission):
        fixed += ("transmission.efficiency",)
    return fixed
BELT_LOADED = {"conventional": conventional, "ima_parallel": ima_hybrid}  # accessories on the engine's belt


def check_built(source: str, kind: str, parameters: np.ndarray, maps, spec: VehicleBase | None = None,
                where: Callable[[str], Path] = Path) -> None:
    """The rules between parts that only the built parameters show (``check_belt_load``,
    ``check_pack_voltage``, ``check_fuel_map_reach``); with the vehicle's ``spec``, which names its
    tables, ``check_table_reach`` too, its errors naming the file ``where`` finds a table's name in.
    InputError naming the key or the table otherwise."""
    check_belt_load(source, kind, parameters, maps)
    check_pack_voltage(source, kind, parameters, maps)
    check_fuel_map_reach(source, kind, parameters, maps)
    if spec is not None:
        check_table_reach(kind, parameters, maps, spec, where)


# The machines on a map of each kind: (its key in the vehicle file, its tables' prefix in Maps, the
# slot of its top speed (None: its torque curve's last speed), whether its map is read at |T|).
MAP_MACHINES = {"ima_parallel": (("motor", "motor", "engine_max_speed_rad_s", False),),
                "series": (("machine", "machine", None, False),), "bev": (("machine", "machine", None, False),),
                "power_split": (("generator", "generator", "generator_max_speed_rad_s", True),
                                ("motor", "motor", "motor_max_speed_rad_s", True))}


def check_table_reach(kind: str, parameters: np.ndarray, maps, spec: VehicleBase,
                      where: Callable[[str], Path] = Path) -> None:
    """Every table's axes over the range the model reads it at (``tables.axis_covers``): beyond an
    axis a look-up holds its edge value, and the model would run on it as if it were data. The
    engine's torque curve and fuel map from its lowest running speed (idle; a series genset's
    cranking speed) to its governed speed (the fuel map's top: ``check_fuel_map_reach``); a
    machine's torque curve and map from standstill to its top speed (the engine's governed speed
    for the Insight's crank-mounted motor, its own for the power split's, else its curve's last),
    its map's torques to its curve's most, generating as motoring; the battery's table over its
    SOC window. Not checked: a gearbox loss map's speeds (see the note at ``GEARBOX_MAP_AXES``)."""
    names, P = TOPOLOGIES[kind].DECLARATION.parameters, TOPOLOGIES[kind].P

    def value(name: str) -> float:
        return float(parameters[getattr(P, name.upper())])

    if has_mapped_engine(kind, parameters):
        e = spec.engine
        lowest_key = "idle_speed_rad_s" if "engine_idle_speed_rad_s" in names else "crank_speed_rad_s"
        lowest, top = value(f"engine_{lowest_key}"), value("engine_max_speed_rad_s")
        needed = f"the engine runs from its engine.{lowest_key} to its engine.max_speed_rad_s"
        for file, speeds in ((e.torque_curves_file, maps.engine_speed_rad_s[0]),
                             (e.fuel_map_file, maps.fuel_speed_rad_s[0])):
            tables.axis_covers(where(file), "speed_rad_s", speeds, lowest, top, needed,
                               tables.IDLE_BELOW_TABLES * speeds[0])
    for key, prefix, top_slot, by_magnitude in MAP_MACHINES.get(kind, ()):
        if "power_curve_machine" in names and value("power_curve_machine") > 0.0:
            continue
        machine = getattr(spec, key)
        curve_speeds = getattr(maps, f"{prefix}_limit_speed_rad_s")[0]
        if top_slot is None:
            top, needed = float(curve_speeds[-1]), f"{key}'s torque curve, which ends there"
        else:
            top = value(top_slot)
            owner = "engine" if top_slot.startswith("engine") else key
            needed = f"{key} turns from standstill to {owner}.max_speed_rad_s"
            tables.axis_covers(where(machine.torque_limits_file), "speed_rad_s", curve_speeds, 0.0, top, needed)
        tables.axis_covers(where(machine.efficiency_map_file), "speed_rad_s", getattr(maps, f"{prefix}_speed_rad_s")[0],
                           0.0, top, needed)
        most = float(np.max(getattr(maps, f"{prefix}_max_torque_nm")))
        torques = getattr(maps, f"{prefix}_torque_nm")[0]
        if by_magnitude:  # read at |T|
            tables.axis_covers(where(machine.efficiency_map_file), "torque_Nm", torques, 0.0, most,
                               f"the map is read at |T| up to {key}'s torque curve")
        else:
            tables.axis_covers(where(machine.efficiency_map_file), "torque_Nm", torques, -most, most,
                               f"{key} motors and generates up to its torque curve",
                               tables.GENERATING_MAP_SHORTFALL * most)
    battery = getattr(spec, "battery", None)
    if getattr(battery, "table_file", None) is not None:
        window = "soc_min" in names
        low, high = (value("soc_min"), value("soc_max")) if window else (0.0, 1.0)
        tables.axis_covers(where(battery.table_file), "soc", maps.battery_soc[0], low, high,
                           "the battery's SOC window, battery.soc_min to soc_max" if window else
                           "this pack has no SOC window: its SOC may go from 0 to 1")


# GEARBOX_MAP_AXES: a gearbox loss map's torques are carried on beyond the map along its last cells'
# lines (``tables.extended_in_torque``): the shipped maps stop at ±700 N·m (TX_5SPD's, the Insight's)
# and ±1,000 N·m (TX_1SPD's), where first gear or the series car's reduction carries up to 1,088 to
# 1,809 N·m. Their speeds stop at 200 rad/s (198 km/h), below the Geo's and the Insight's governed
# speed in top gear (210 and 276 rad/s), which their road load keeps them from; beyond, the loss is
# held: spin losses grow with speed by no rule the map gives, so that axis is not checked.


def has_mapped_engine(kind: str, parameters: np.ndarray) -> bool:
    """Whether the vehicle has an engine read from a torque curve and a fuel map (not a lumped one,
    nor one whose efficiency is a curve of its power)."""
    names, P = TOPOLOGIES[kind].DECLARATION.parameters, TOPOLOGIES[kind].P
    return "engine_max_speed_rad_s" in names and not any(flag in names and parameters[getattr(P, flag.upper())] > 0.0
                                                         for flag in ("lumped", "power_curve_engine"))


def check_fuel_map_reach(source: str, kind: str, parameters: np.ndarray, maps) -> None:
    """An engine on a fuel map governed no faster than the map's last speed: beyond it a look-up
    holds that speed's fuel while the power T·ω grows (a map cut at 200 rad/s of an engine
    turning to 628 ran it at 113 % brake efficiency)."""
    if not has_mapped_engine(kind, parameters):
        return  # no engine, or one whose efficiency is a curve of its power
    P = TOPOLOGIES[kind].P
    top = float(maps.fuel_speed_rad_s[0][-1])
    if parameters[P.ENGINE_MAX_SPEED_RAD_S] > top * (1.0 + tables.FUEL_MAP_ROUNDING):
        raise InputError(source, "engine.max_speed_rad_s", f"at most the fuel map's last speed, {top:.7g} rad/s (beyond "
                         f"it the map's fuel would not grow with the engine's power)",
                         float(parameters[P.ENGINE_MAX_SPEED_RAD_S]))


def check_pack_voltage(source: str, kind: str, parameters: np.ndarray, maps) -> None:
    """The pack's open-circuit voltage inside its own limits, [min_voltage_v, max_voltage_v], over
    its SOC window (soc_min to soc_max; 0 to 1 where the pack has none): above its maximum it
    could take no charge, below its minimum give none (a module count or a limit in the wrong
    unit, not a battery)."""
    topology = TOPOLOGIES[kind]
    names = topology.DECLARATION.parameters
    P = topology.P
    if "battery_min_voltage_v" not in names or ("internal_resistance_battery" in names
                                                 and parameters[P.INTERNAL_RESISTANCE_BATTERY] <= 0.0):
        return  # no battery, or one of constant efficiency (FASTSim's), which has no voltage
    low, high = (parameters[P.SOC_MIN], parameters[P.SOC_MAX]) if "soc_min" in names else (0.0, 1.0)
    knots = maps.battery_soc[0]
    socs = np.unique(np.concatenate([[low, high], knots[(knots > low) & (knots < high)]]))
    pack_v = np.interp(socs, knots, maps.battery_open_circuit_v)
    lowest, highest = int(np.argmin(pack_v)), int(np.argmax(pack_v))
    if pack_v[highest] > parameters[P.BATTERY_MAX_VOLTAGE_V]:
        raise InputError(source, "battery.max_voltage_v", f"at least the pack's open-circuit voltage over its SOC "
                         f"window, {pack_v[highest]:.1f} V at SOC {socs[highest]:g}",
                         float(parameters[P.BATTERY_MAX_VOLTAGE_V]))
    if pack_v[lowest] < parameters[P.BATTERY_MIN_VOLTAGE_V]:
        raise InputError(source, "battery.min_voltage_v", f"at most the pack's open-circuit voltage over its SOC "
                         f"window, {pack_v[lowest]:.1f} V at SOC {socs[lowest]:g}",
                         float(parameters[P.BATTERY_MIN_VOLTAGE_V]))


def check_belt_load(source: str, kind: str, parameters: np.ndarray, maps) -> None:
    """The belt-driven accessories (an A/C compressor, ``accessory.mechanical_load_w``) within what
    the engine gives at idle, T_max(ω_idle)·ω_idle: an idling engine carries them, and beyond its
    full load the model would run it past its curve (20 kW on the Insight had it give 228 N·m at
    idle, where its curve gives 80). InputError otherwise. FASTSim's lumped engine has no idle."""
    topology = BELT_LOADED.get(kind)
    if topology is None or parameters[topology.P.ACCESSORY_MECHANICAL_W] <= 0.0:
        return
    P = topology.P
    if "lumped" in topology.DECLARATION.parameters and parameters[P.LUMPED] > 0.0:
        return
    idle = parameters[P.ENGINE_IDLE_SPEED_RAD_S]
    most_w = float(np.interp(idle, maps.engine_speed_rad_s[0], maps.engine_full_load_nm)) * idle
    if parameters[P.ACCESSORY_MECHANICAL_W] > most_w:
        raise InputError(source, "accessory.mechanical_load_w", f"at most what the engine gives at idle, {most_w:.0f} W "
                         f"(its full load at {idle:.0f} rad/s)", float(parameters[P.ACCESSORY_MECHANICAL_W]))
