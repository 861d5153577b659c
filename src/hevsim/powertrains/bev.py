"""A battery-electric car: battery → one electric machine → single reduction → wheels; the
accessories draw from the battery. No control choice is left (u is empty): the brakes' blending
curve says how much of a braking request the machine may regenerate.

The machine is either an efficiency map on (speed, torque) with a torque curve (ADVISOR's
description) or an efficiency curve on |shaft power|/P_max with a power limit (FASTSim's);
the battery either Voc(SOC) behind R(SOC) (``battery.current``) or a constant efficiency
each way (FASTSim 3's).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..components import battery, brakes, motor, transmission, vehicle
from ..components.interpolation import cell_near, lerp
from ..jit import compiled, inlined
from .declaration import Declaration
from .loop import clear, compile_strategy, no_boundary

DECLARATION = Declaration(
    kind="bev", module=__name__,
    parameters=("reduction_ratio", "reduction_efficiency", "power_curve_machine", "machine_max_power_w",
                "machine_max_torque_nm", "machine_inertia_kg_m2", "machine_torque_scale", "internal_resistance_battery",
                "battery_efficiency_one_way", "battery_capacity_j", "battery_capacity_ah",
                "battery_coulombic_efficiency", "battery_min_voltage_v", "battery_max_voltage_v",
                "battery_max_power_w", "soc_min", "soc_max", "accessory_electrical_w", "regen_max_share",
                "regen_fade_a", "regen_fade_b_per_mph", "soc_initial", "charger_efficiency"),
    point=("machine_speed_rad_s", "machine_torque_nm", "machine_electrical_w", "battery_current_a",
           "regen_share", "reduction_loss_w", "machine_loss_w", "battery_loss_w", "machine_inertia_w",
           "battery_accessory_w"),
    state=("soc", "machine_speed_before_rad_s"),
    modes=("stopped", "drive", "regen", "coast"),
    limits=("none", "machine_torque", "machine_power", "battery_power", "soc_low", "soc_high"),
    internal_flows=("machine_electrical_w", "battery_accessory_w"),
)
P, Pt, S, U = DECLARATION.P, DECLARATION.Pt, DECLARATION.S, DECLARATION.U
STOPPED, DRIVE, REGEN, COAST = range(4)
NO_LIMIT, MACHINE_TORQUE, MACHINE_POWER, BATTERY_POWER, SOC_LOW, SOC_HIGH = range(6)
CELLS = 6  # torque curve, efficiency map (2), power curve, battery SOC


class Maps(NamedTuple):
    """Tables, SI. Grids are ``components.interpolation.grid`` rows (knots, inverse widths)."""

    machine_limit_speed_rad_s: np.ndarray   # grid of the torque curve (map machine)
    machine_max_torque_nm: np.ndarray
    machine_speed_rad_s: np.ndarray         # grid of the efficiency map
    machine_torque_nm: np.ndarray           # grid of the efficiency map
    machine_efficiency: np.ndarray          # [speed, torque]
    power_fraction: np.ndarray              # grid of the power-curve machine's efficiency
    power_efficiency: np.ndarray
    battery_soc: np.ndarray                 # grid of the three battery curves (Rint battery)
    battery_open_circuit_v: np.ndarray
    battery_discharge_resistance_ohm: np.ndarray
    battery_charge_resistance_ohm: np.ndarray


@inlined
def machine_efficiency(p, maps, speed_rad_s: float, shaft_w: float, cells: np.ndarray) -> float:
    """The machine's efficiency at this shaft power and speed, from whichever description it has."""
    if p[P.POWER_CURVE_MACHINE] > 0.0:
        eta, cells[3] = motor.power_curve_efficiency(shaft_w, p[P.MACHINE_MAX_POWER_W], maps.power_fraction,
                                                     maps.power_efficiency, cells[3])
        return eta
    torque = shaft_w / speed_rad_s if speed_rad_s > 0.0 else 0.0
    eta, (cells[1], cells[2]) = motor.efficiency(speed_rad_s, torque / p[P.MACHINE_TORQUE_SCALE],
                                                 maps.machine_speed_rad_s, maps.machine_torque_nm,
                                                 maps.machine_efficiency, (cells[1], cells[2]))
    return eta


@inlined
def shaft_power_for(p, maps, speed_rad_s: float, electrical_w: float, cells: np.ndarray) -> float:
    """Shaft power, W, that draws (> 0) or delivers (< 0) this electrical power."""
    if p[P.POWER_CURVE_MACHINE] > 0.0:
        return motor.mechanical_power_for_electrical(electrical_w, p[P.MACHINE_MAX_POWER_W], maps.power_fraction,
                                                     maps.power_efficiency)
    shaft_w = electrical_w
    for _ in range(8):  # the map's efficiency at the torque it gives: a fixed point, fast on a smooth map
        eta = machine_efficiency(p, maps, speed_rad_s, shaft_w, cells)
        shaft_w = electrical_w * eta if electrical_w > 0.0 else electrical_w / eta
    return shaft_w


@inlined
def battery_limits(p, maps, soc: float, cells: np.ndarray) -> tuple[float, float, float, float, float]:
    """(largest discharge power, largest charge power, both W at the terminals; Voc V, R
    discharging Ω, R charging Ω) of the battery at this SOC."""
    if p[P.INTERNAL_RESISTANCE_BATTERY] <= 0.0:
        return p[P.BATTERY_MAX_POWER_W], p[P.BATTERY_MAX_POWER_W], 0.0, 0.0, 0.0
    cells[4], t = cell_near(maps.battery_soc, soc, cells[4])
    voc = lerp(maps.battery_open_circuit_v, cells[4], t)
    r_dis = lerp(maps.battery_discharge_resistance_ohm, cells[4], t)
    r_chg = lerp(maps.battery_charge_resistance_ohm, cells[4], t)
    discharge = min(battery.discharge_power_limit(voc, r_dis, p[P.BATTERY_MIN_VOLTAGE_V]), p[P.BATTERY_MAX_POWER_W])
    charge = min(battery.charge_power_limit(voc, r_chg, p[P.BATTERY_MAX_VOLTAGE_V]), p[P.BATTERY_MAX_POWER_W])
    return discharge, charge, voc, r_dis, r_chg


@compiled
def soc_window_limits(p, soc: float, voc: float, r_dis: float, r_chg: float, dt_s: float) -> tuple[float, float]:
    """(largest discharge, largest charge power), W at the terminals, that keep SOC within
    [soc_min, soc_max] to the end of the step: ``battery.soc_window_power_limits`` for the Rint
    battery; for the constant-efficiency one, the energy to the edge over dt, ×η out, ÷η in."""
    if p[P.INTERNAL_RESISTANCE_BATTERY] > 0.0:
        return battery.soc_window_power_limits(soc, p[P.SOC_MIN], p[P.SOC_MAX], p[P.BATTERY_CAPACITY_AH],
                                               p[P.BATTERY_COULOMBIC_EFFICIENCY], voc, r_dis, r_chg, dt_s)
    per_share, eta = p[P.BATTERY_CAPACITY_J] / dt_s, p[P.BATTERY_EFFICIENCY_ONE_WAY]
    return max(soc - p[P.SOC_MIN], 0.0) * per_share * eta, max(p[P.SOC_MAX] - soc, 0.0) * per_share / eta


@inlined
def evaluate(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, u: np.ndarray, state, dt_s: float,
             point: np.ndarray, cells: np.ndarray) -> bool:
    """The operating point that delivers ``wheel_torque_nm`` at ``wheel_speed_rad_s`` (braking:
    the blended share of it), written to ``point``; False if a limit of the machine or the
    battery stops it delivering a traction request (``point`` then holds the most it can)."""
    clear(point)
    ratio = p[P.REDUCTION_RATIO]
    machine_speed = wheel_speed_rad_s * ratio
    share = 1.0
    if wheel_torque_nm < 0.0:
        share = brakes.regenerative_share(wheel_speed_rad_s * p[P.WHEEL_RADIUS_M], p[P.REGEN_MAX_SHARE],
                                          p[P.REGEN_FADE_A], p[P.REGEN_FADE_B_PER_MPH])
    wheel_nm = wheel_torque_nm * share
    previous = state[S.MACHINE_SPEED_BEFORE_RAD_S]
    # the rotor, and a mass factor's gear-dependent part as the inertia it stands for (crank.inertia_kg_m2)
    inertia = p[P.MACHINE_INERTIA_KG_M2] + p[P.MASS_FACTOR_PER_RATIO_SQUARED] * p[P.MASS_KG] * p[P.WHEEL_RADIUS_M] ** 2
    inertia_w = vehicle.kinetic_change_w(inertia, previous, machine_speed, dt_s)
    shaft_w = transmission.lumped_input_power(wheel_nm * wheel_speed_rad_s, p[P.REDUCTION_EFFICIENCY]) + inertia_w

    limit = NO_LIMIT
    if p[P.POWER_CURVE_MACHINE] > 0.0:
        most_w, by_torque = motor.power_curve_limit_w(p[P.MACHINE_MAX_POWER_W], p[P.MACHINE_MAX_TORQUE_NM],
                                                      machine_speed)
        if abs(shaft_w) > most_w:
            shaft_w, limit = min(max(shaft_w, -most_w), most_w), MACHINE_TORQUE if by_torque else MACHINE_POWER
    elif machine_speed > 0.0:
        most_nm, cells[0] = motor.torque_limit(machine_speed, maps.machine_limit_speed_rad_s,
                                               maps.machine_max_torque_nm, cells[0])
        most_w = p[P.MACHINE_TORQUE_SCALE] * most_nm * machine_speed
        if abs(shaft_w) > most_w:
            shaft_w, limit = min(max(shaft_w, -most_w), most_w), MACHINE_TORQUE
    eta = machine_efficiency(p, maps, machine_speed, shaft_w, cells)
    electrical_w = motor.electrical_power(shaft_w, 1.0, eta)

    soc = state[S.SOC]
    accessory = p[P.ACCESSORY_ELECTRICAL_W]
    discharge_max, charge_max, voc, r_dis, r_chg = battery_limits(p, maps, soc, cells)
    window_discharge, window_charge = soc_window_limits(p, soc, voc, r_dis, r_chg, dt_s)
    if electrical_w > 0.0 and electrical_w + accessory > min(discharge_max, window_discharge):
        # empty, or nearly: traction gets what the window leaves once the accessories are carried
        electrical_w = max(min(discharge_max, window_discharge) - accessory, 0.0)
        limit = SOC_LOW if window_discharge < discharge_max else BATTERY_POWER
    elif electrical_w < 0.0 and electrical_w + accessory < -min(charge_max, window_charge):
        # full, or nearly: regeneration only up to what the window still takes (at full, the accessories)
        electrical_w = min(-min(charge_max, window_charge) - accessory, 0.0)
        limit = SOC_HIGH if window_charge < charge_max else BATTERY_POWER
    if limit != NO_LIMIT:
        shaft_w = shaft_power_for(p, maps, machine_speed, electrical_w, cells)
        eta = machine_efficiency(p, maps, machine_speed, shaft_w, cells)
        electrical_w = motor.electrical_power(shaft_w, 1.0, eta)
        # back through the reduction to the wheels: the inverse of lumped_input_power
        drive_w = shaft_w - inertia_w
        eff = p[P.REDUCTION_EFFICIENCY]
        wheel_w = drive_w * eff if drive_w > 0.0 else drive_w / eff
        wheel_nm = wheel_w / wheel_speed_rad_s if wheel_speed_rad_s > 0.0 else 0.0
    feasible = limit == NO_LIMIT or wheel_torque_nm < 0.0
    # an empty battery cannot carry the accessories either: they get what the window leaves
    if electrical_w + accessory > window_discharge:
        accessory, limit = max(window_discharge - electrical_w, 0.0), SOC_LOW
    terminal_w = electrical_w + accessory
    if p[P.INTERNAL_RESISTANCE_BATTERY] > 0.0:
        current = battery.current(terminal_w, voc, r_dis if terminal_w > 0.0 else r_chg)
        stored = battery.stored(current, p[P.BATTERY_COULOMBIC_EFFICIENCY])
        chemical_w = voc * stored
    else:
        current = 0.0
        chemical_w = battery.constant_efficiency_chemical_power(terminal_w, p[P.BATTERY_EFFICIENCY_ONE_WAY])

    point[Pt.WHEEL_TORQUE_NM] = wheel_nm
    if wheel_speed_rad_s <= 0.0:
        point[Pt.MODE] = STOPPED
    else:
        point[Pt.MODE] = DRIVE if shaft_w > 0.0 else (REGEN if shaft_w < 0.0 else COAST)
    point[Pt.LIMIT] = limit
    point[Pt.BATTERY_TERMINAL_W] = terminal_w
    point[Pt.BATTERY_CHEMICAL_W] = chemical_w
    point[Pt.ACCESSORY_W] = accessory
    point[Pt.MACHINE_SPEED_RAD_S] = machine_speed
    point[Pt.MACHINE_TORQUE_NM] = shaft_w / machine_speed if machine_speed > 0.0 else 0.0
    point[Pt.MACHINE_ELECTRICAL_W] = electrical_w
    point[Pt.BATTERY_CURRENT_A] = current
    point[Pt.REGEN_SHARE] = share
    point[Pt.REDUCTION_LOSS_W] = shaft_w - inertia_w - wheel_nm * wheel_speed_rad_s
    point[Pt.MACHINE_LOSS_W] = electrical_w - shaft_w
    point[Pt.BATTERY_LOSS_W] = chemical_w - terminal_w
    point[Pt.MACHINE_INERTIA_W] = inertia_w
    point[Pt.BATTERY_ACCESSORY_W] = battery.accessory_share_w(accessory, terminal_w)
    return feasible


@inlined
def no_choice(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, state, dt_s: float, u: np.ndarray,
              point: np.ndarray, cells: np.ndarray) -> None:
    """A BEV leaves nothing to choose (``u`` is empty)."""
    evaluate(p, maps, wheel_speed_rad_s, wheel_torque_nm, u, state, dt_s, point, cells)


@inlined
def advance(p, maps, state, point: np.ndarray, dt_s: float) -> None:
    """SOC from the charge (Rint battery) or the energy (constant-efficiency battery) drawn."""
    if p[P.INTERNAL_RESISTANCE_BATTERY] > 0.0:
        change = battery.soc_rate(point[Pt.BATTERY_CURRENT_A], p[P.BATTERY_CAPACITY_AH],
                                  p[P.BATTERY_COULOMBIC_EFFICIENCY]) * dt_s
    else:
        change = -point[Pt.BATTERY_CHEMICAL_W] * dt_s / p[P.BATTERY_CAPACITY_J]
    state[S.SOC] = battery.soc_after(state[S.SOC], change, p[P.SOC_MIN], p[P.SOC_MAX])
    state[S.MACHINE_SPEED_BEFORE_RAD_S] = point[Pt.MACHINE_SPEED_RAD_S]


def initial_state(parameters: np.ndarray, speed_mps: float) -> np.ndarray:
    """The battery at its initial SOC, the machine turning with the car at the cycle's first speed."""
    return np.array([parameters[P.SOC_INITIAL], speed_mps / parameters[P.WHEEL_RADIUS_M] * parameters[P.REDUCTION_RATIO]])


# Does a fuel figure need its battery brought back to where it began (SOC correction)?
CHARGE_SUSTAINING = False
STRATEGIES = {"none": compile_strategy(DECLARATION, no_choice, no_boundary, advance)}


def recharge_efficiency(parameters: np.ndarray) -> float:
    """Cell energy restored per unit of wall (AC) energy: the charger's efficiency times the
    battery's on the way in (its coulombic efficiency for an Rint battery, whose I²R at the
    charging current is not modelled)."""
    battery_in = (parameters[P.BATTERY_COULOMBIC_EFFICIENCY] if parameters[P.INTERNAL_RESISTANCE_BATTERY] > 0.0
                  else parameters[P.BATTERY_EFFICIENCY_ONE_WAY])
    return parameters[P.CHARGER_EFFICIENCY] * battery_in
