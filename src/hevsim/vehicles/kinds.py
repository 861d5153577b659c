"""Building the parameter record and maps of each topology on the shared loop from its
validated vehicle file (the IMA parallel hybrid's are built in ``loader``)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..components.interpolation import grid
from ..powertrains import bev, conventional
from ..powertrains.declaration import CHASSIS
from ..units import J_PER_KWH, MPS_PER_KMH
from . import tables
from .schema import (BevSpec, ConventionalSpec, EfficiencyCurveEngine, FuelMapEngine, LumpedTransmission,
                     MapMachine, TractionInternalResistanceBattery, VehicleBase)

Table = Callable[[str, str], Path]  # (the key naming the file, its name) -> its path
UNUSED_GRID = grid([0.0, 1.0])
UNUSED_CURVE = np.ones(2)
UNUSED_MAP = np.ones((2, 2))


def record(enum, values: dict[str, float], spec: VehicleBase) -> np.ndarray:
    """The topology's parameter vector: the chassis from the file, then ``values`` by slot name."""
    p = np.zeros(len(enum))
    for name in CHASSIS:
        p[enum[name.upper()]] = getattr(spec.chassis, name)
    for name, value in values.items():
        p[enum[name.upper()]] = value
    return p


def efficiency_curve(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """An efficiency against the fraction of maximum power: ``power_fraction``, ``efficiency``."""
    fraction, efficiency = tables.curve(path, "power_fraction", ("efficiency",))
    tables.require(path, "power_fraction", fraction, "values in [0, 1]", (fraction >= 0.0) & (fraction <= 1.0))
    tables.require(path, "efficiency", efficiency, "values in (0, 1]", (efficiency > 0.0) & (efficiency <= 1.0))
    return grid(fraction), efficiency


def engine_tables(engine: FuelMapEngine, table: Table) -> tuple[np.ndarray, ...]:
    """Torque curves and fuel map of an engine on its map (the IMA hybrid's file layout)."""
    curves = table("engine.torque_curves_file", engine.torque_curves_file)
    speed, full_load, closed = tables.curve(curves, "speed_rad_s", ("max_torque_Nm", "closed_throttle_torque_Nm"))
    tables.require(curves, "closed_throttle_torque_Nm", closed, "values ≤ 0 (a drag torque)", closed <= 0.0)
    tables.require(curves, "max_torque_Nm", full_load, "values ≥ 0", full_load >= 0.0)
    fuel_file = table("engine.fuel_map_file", engine.fuel_map_file)
    fuel_speed, fuel_torque, fuel = tables.grid_map(fuel_file, "speed_rad_s", "torque_Nm", "fuel_rate_g_s")
    tables.require(fuel_file, "fuel_rate_g_s", fuel, "values ≥ 0", fuel >= 0.0)
    return grid(speed), full_load, closed, grid(fuel_speed), grid(fuel_torque), fuel


def gearbox(spec: ConventionalSpec, table: Table) -> tuple[np.ndarray, ...]:
    t = spec.transmission
    if isinstance(t, LumpedTransmission):
        speed, torque, loss = tables.constant_gearbox_loss(1.0, 1)
        return np.ones(1), np.zeros(0), grid(speed), grid(torque), loss
    if t.efficiency is not None:
        speed, torque, loss = tables.constant_gearbox_loss(t.efficiency, len(t.gear_ratios))
    else:
        path = table("transmission.efficiency_map_file", t.efficiency_map_file)
        speed, torque, efficiency = tables.grid_map(path, "output_speed_rad_s", "output_torque_Nm", "efficiency",
                                                    by="gear")
        tables.require(path, "efficiency", efficiency, "values in [0, 1]", (efficiency >= 0.0) & (efficiency <= 1.0))
        loss = tables.gearbox_loss_from_efficiency(torque, efficiency)
    ratios = np.asarray(t.gear_ratios) * t.final_drive_ratio
    return ratios, np.asarray(t.upshift_speeds_kmh) * MPS_PER_KMH, grid(speed), grid(torque), loss


def build_conventional(spec: ConventionalSpec, table: Table) -> tuple[np.ndarray, conventional.Maps]:
    e = spec.engine
    ratios, upshift, gear_speed, gear_torque, gear_loss = gearbox(spec, table)
    if isinstance(e, EfficiencyCurveEngine):
        fraction, efficiency = efficiency_curve(table("engine.efficiency_file", e.efficiency_file))
        engine_maps = (UNUSED_GRID, UNUSED_CURVE, -UNUSED_CURVE, UNUSED_GRID, UNUSED_GRID, UNUSED_MAP)
        engine_values = {"engine_max_power_w": e.max_power_w, "lumped": 1.0,
                         "drivetrain_efficiency": spec.transmission.efficiency}
    else:
        fraction, efficiency = UNUSED_GRID, UNUSED_CURVE
        engine_maps = engine_tables(e, table)
        engine_values = {"engine_idle_speed_rad_s": e.idle_speed_rad_s, "engine_launch_speed_rad_s": e.launch_speed_rad_s,
                         "engine_max_speed_rad_s": e.max_speed_rad_s, "engine_inertia_kg_m2": e.inertia_kg_m2,
                         "engine_rev_rate_rad_s2": e.rev_rate_rad_s2, "drivetrain_efficiency": 1.0,
                         "min_time_in_gear_s": spec.transmission.min_time_in_gear_s}
    p = record(conventional.P, {**engine_values, "fuel_lhv_j_per_g": e.fuel_lhv_j_per_g, "final_drive_scale": 1.0,
                                "accessory_mechanical_w": spec.accessory.mechanical_load_w}, spec)
    maps = conventional.Maps(*engine_maps, fraction, efficiency, ratios, upshift, gear_speed, gear_torque, gear_loss)
    return p, maps


def machine_tables(machine: MapMachine, table: Table) -> tuple[np.ndarray, ...]:
    limits = table("machine.torque_limits_file", machine.torque_limits_file)
    limit_speed, max_torque = tables.curve(limits, "speed_rad_s", ("max_motoring_torque_Nm",))
    tables.require(limits, "max_motoring_torque_Nm", max_torque, "values ≥ 0", max_torque >= 0.0)
    path = table("machine.efficiency_map_file", machine.efficiency_map_file)
    speed, torque, efficiency = tables.grid_map(path, "speed_rad_s", "torque_Nm", "efficiency")
    tables.require(path, "efficiency", efficiency, "values in (0, 1]", (efficiency > 0.0) & (efficiency <= 1.0))
    return grid(limit_speed), max_torque, grid(speed), grid(torque), efficiency


def build_bev(spec: BevSpec, table: Table) -> tuple[np.ndarray, bev.Maps]:
    m, b = spec.machine, spec.battery
    if isinstance(m, MapMachine):
        machine_maps = machine_tables(m, table)
        fraction, efficiency = UNUSED_GRID, UNUSED_CURVE
        machine_values = {"machine_torque_scale": m.torque_scale}
    else:
        machine_maps = (UNUSED_GRID, UNUSED_CURVE, UNUSED_GRID, UNUSED_GRID, UNUSED_MAP)
        fraction, efficiency = efficiency_curve(table("machine.efficiency_file", m.efficiency_file))
        machine_values = {"power_curve_machine": 1.0, "machine_max_power_w": m.max_power_w}
    if isinstance(b, TractionInternalResistanceBattery):
        from .loader import battery_tables

        battery_maps = tuple(battery_tables(spec, table))
        battery_values = {"internal_resistance_battery": 1.0, "battery_capacity_ah": b.capacity_ah,
                          "battery_coulombic_efficiency": b.coulombic_efficiency,
                          "battery_min_voltage_v": b.min_voltage_v, "battery_max_voltage_v": b.max_voltage_v}
    else:
        battery_maps = (UNUSED_GRID, UNUSED_CURVE, UNUSED_CURVE, UNUSED_CURVE)
        battery_values = {"battery_efficiency_one_way": b.efficiency_one_way,
                          "battery_capacity_j": b.capacity_kwh * J_PER_KWH}
    p = record(bev.P, {**machine_values, **battery_values, "reduction_ratio": spec.reduction.ratio,
                       "reduction_efficiency": spec.reduction.efficiency,
                       "machine_inertia_kg_m2": m.rotor_inertia_kg_m2, "battery_max_power_w": b.max_power_w,
                       "soc_min": b.soc_min, "soc_max": b.soc_max, "soc_initial": b.soc_initial,
                       "accessory_electrical_w": spec.accessory.electrical_load_w,
                       "regen_max_share": spec.brakes.regen_max_share, "regen_fade_a": spec.brakes.regen_fade_a,
                       "regen_fade_b_per_mph": spec.brakes.regen_fade_b_per_mph}, spec)
    return p, bev.Maps(*machine_maps, fraction, efficiency, *battery_maps)


BUILDERS = {"conventional": build_conventional, "bev": build_bev}
