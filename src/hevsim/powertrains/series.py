"""A series hybrid: engine → generator → DC bus ← battery → traction machine → single
reduction → wheels. The engine drives only the generator; the wheels are driven (and braked)
by the traction machine alone. The accessories draw from the bus.

The control u is the engine's shaft power (0: the engine stopped). The engine runs on its
best-efficiency line, the speed of least fuel for each power, computed once from its fuel map
when the vehicle is loaded (``components.engine.best_efficiency_line``, ADVISOR PTC_SER's
genset locus); the generator turns its power into electrical power at a constant efficiency
(ADVISOR GC_ETA95). A start is cranked by the generator from the battery and costs its cranking
energy, drawn over the engine's run-up to its cranking speed whatever the step; the engine keeps
minimum on and off times. The battery is Voc(SOC) behind R(SOC), and
``evaluate`` holds it inside its voltage limits and its SOC window: the power it may give or
take over a piece is at most what brings the SOC to the window's edge at the piece's end.

Two strategies, each compiled with the loop (``STRATEGIES``): ADVISOR's thermostat (engine on
at low SOC, off at high SOC, at one power) and a power follower (the engine's power follows the
bus's demand plus a charging term on the SOC deficit), both charge-sustaining; a running genset
of either carries what the battery cannot, up to its top (``genset_power_w``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..components import battery, brakes, engine, motor, transmission, vehicle
from ..components.interpolation import interp1
from ..jit import compiled, inlined
from . import crank
from .declaration import Declaration
from .loop import clear, compile_strategy, no_boundary

DECLARATION = Declaration(
    kind="series", module=__name__,
    parameters=("reduction_ratio", "machine_torque_scale", "machine_inertia_kg_m2", "generator_efficiency",
                "generator_max_power_w", "engine_max_speed_rad_s", "engine_crank_speed_rad_s",
                "engine_inertia_kg_m2", "engine_rev_rate_rad_s2", "fuel_lhv_j_per_g", "battery_capacity_ah",
                "battery_coulombic_efficiency", "battery_min_voltage_v", "battery_max_voltage_v",
                "battery_max_power_w", "soc_min", "soc_max", "soc_initial", "accessory_electrical_w", "soc_low",
                "soc_high", "genset_min_power_w", "genset_max_power_w", "charge_power_w", "engine_min_on_s",
                "engine_min_off_s", "power_curve_engine", "engine_max_power_w", "power_curve_machine",
                "machine_max_power_w", "machine_max_torque_nm", "internal_resistance_battery",
                "battery_efficiency_one_way", "battery_capacity_j",
                "fade_blending", "regen_max_share", "regen_fade_a", "regen_fade_b_per_mph", "charger_efficiency"),
    point=("machine_speed_rad_s", "machine_torque_nm", "machine_electrical_w", "engine_speed_rad_s",
           "engine_torque_nm", "generator_electrical_w", "battery_current_a", "battery_voltage_v", "regen_share",
           "regen_to_battery_w", "engine_loss_w", "generator_loss_w", "cranking_loss_w", "machine_loss_w",
           "reduction_loss_w", "battery_loss_w", "machine_inertia_w", "battery_accessory_w"),
    state=("soc", "machine_speed_before_rad_s", "engine_running", "time_since_switch_s", "soc_rate_per_s"),
    modes=("stopped", "electric", "regen", "genset_stopped", "genset_drive", "genset_regen"),
    limits=("none", "machine_torque", "battery_power", "soc_low", "soc_high", "engine_torque"),
    controls=("engine_power_watts",),
    engine_on_modes=("genset_stopped", "genset_drive", "genset_regen"),
    # regen_to_battery_w: the part of the battery's charging that braking gave (the rest the genset's)
    internal_flows=("machine_electrical_w", "generator_electrical_w", "regen_to_battery_w", "battery_accessory_w"),
)
P, Pt, S, U = DECLARATION.P, DECLARATION.Pt, DECLARATION.S, DECLARATION.U
STOPPED, ELECTRIC, REGEN, GENSET_STOPPED, GENSET_DRIVE, GENSET_REGEN = range(6)
NO_LIMIT, MACHINE_TORQUE, BATTERY_POWER, SOC_LOW, SOC_HIGH, ENGINE_TORQUE = range(6)
# warm-start cells: machine torque curve, machine map (2), battery SOC, engine curves, fuel map
# (2), reduction loss map (2), best-efficiency line, regeneration share, the engine's and the
# machine's efficiency curves (FASTSim's descriptions)
CELLS = 13
MACHINE_CURVE, MACHINE_MAP, SOC_CELL, ENGINE_CURVE = 0, (1, 2), 3, 4
FUEL, REDUCTION, LINE, SHARE = (5, 6), (7, 8), 9, 10


class Maps(NamedTuple):
    """Tables, SI. Grids are ``components.interpolation.grid`` rows (knots, inverse widths)."""

    machine_limit_speed_rad_s: np.ndarray   # grid of the machine's torque curve
    machine_max_torque_nm: np.ndarray
    machine_speed_rad_s: np.ndarray         # grids of its efficiency map
    machine_torque_nm: np.ndarray
    machine_efficiency: np.ndarray          # [speed, torque]
    engine_speed_rad_s: np.ndarray          # grid of the engine's torque curves
    engine_full_load_nm: np.ndarray
    engine_closed_throttle_nm: np.ndarray
    fuel_speed_rad_s: np.ndarray            # grids of the fuel map
    fuel_torque_nm: np.ndarray
    fuel_rate_g_s: np.ndarray               # [speed, torque]
    line_power_w: np.ndarray                # grid of the best-efficiency line (engine shaft power)
    line_speed_rad_s: np.ndarray            # the engine speed of least fuel at each power
    reduction_speed_rad_s: np.ndarray       # grids of the reduction's loss map (wheel side)
    reduction_torque_nm: np.ndarray
    reduction_loss_nm: np.ndarray           # [1, speed, torque]
    regen_speed_mps: np.ndarray             # grid of the share of braking the machine may take
    regen_share: np.ndarray
    battery_soc: np.ndarray                 # grid of the battery's curves
    battery_open_circuit_v: np.ndarray
    battery_discharge_resistance_ohm: np.ndarray
    battery_charge_resistance_ohm: np.ndarray
    power_fraction: np.ndarray              # grid of the engine's efficiency against P/P_max (FASTSim's)
    power_efficiency: np.ndarray
    machine_power_fraction: np.ndarray      # grid of the machine's efficiency against |P|/P_max (FASTSim's)
    machine_power_efficiency: np.ndarray


# --- components on this bus ------------------------------------------------------------------

@compiled
def machine_efficiency(p, maps, speed_rad_s: float, shaft_w: float, cells: np.ndarray) -> float:
    """The traction machine's efficiency at this shaft power and speed: its map read at the same
    fraction of its torque when scaled (ADVISOR's mc_trq_scale convention), or its curve against
    |P|/P_max (FASTSim's)."""
    if p[P.POWER_CURVE_MACHINE] > 0.0:
        eta, cells[12] = motor.power_curve_efficiency(shaft_w, p[P.MACHINE_MAX_POWER_W], maps.machine_power_fraction,
                                                      maps.machine_power_efficiency, cells[12])
        return eta
    torque = shaft_w / speed_rad_s if speed_rad_s > 0.0 else 0.0
    eta, (cells[1], cells[2]) = motor.efficiency(speed_rad_s, torque / p[P.MACHINE_TORQUE_SCALE],
                                                 maps.machine_speed_rad_s, maps.machine_torque_nm,
                                                 maps.machine_efficiency, (cells[1], cells[2]))
    return eta


@compiled
def machine_shaft_for(p, maps, speed_rad_s: float, electrical_w: float, cells: np.ndarray) -> float:
    """Shaft power, W, that draws (> 0) or delivers (< 0) this electrical power: the fixed point
    of P_shaft = P_elec·η(P_shaft) motoring, P_elec/η generating (fast on a smooth map); for a
    power-curve machine, the root of its strictly increasing P_elec(P_shaft)."""
    if p[P.POWER_CURVE_MACHINE] > 0.0:
        return motor.mechanical_power_for_electrical(electrical_w, p[P.MACHINE_MAX_POWER_W],
                                                     maps.machine_power_fraction, maps.machine_power_efficiency)
    shaft_w = electrical_w
    for _ in range(8):
        eta = machine_efficiency(p, maps, speed_rad_s, shaft_w, cells)
        shaft_w = electrical_w * eta if electrical_w > 0.0 else electrical_w / eta
    return shaft_w


@inlined
def wheel_torque_of(p, maps, input_nm: float, wheel_speed_rad_s: float, first_guess_nm: float,
                    cells: np.ndarray) -> float:
    """Wheel torque, N·m, for a reduction input torque: the root of T_w = N·T_in − T_loss(ω_w, T_w)
    (the loss read at the output, where the map is tabulated; its slope is far below 1)."""
    out = first_guess_nm
    for _ in range(4):
        loss, (cells[7], cells[8]) = transmission.loss_torque(0, wheel_speed_rad_s, out, maps.reduction_speed_rad_s,
                                                              maps.reduction_torque_nm, maps.reduction_loss_nm,
                                                              (cells[7], cells[8]))
        out = transmission.wheel_torque(input_nm, p[P.REDUCTION_RATIO], loss, wheel_speed_rad_s)
    return out


@compiled
def genset_point(p, maps, power_w: float, cells: np.ndarray) -> tuple[float, float, float, int]:
    """(engine speed rad/s, torque N·m, shaft power W, limit) of the engine giving ``power_w`` on its
    best-efficiency line: ω = line(P), T = P/ω, at most its full-load torque there and the
    generator's power limit. An engine described by its efficiency against power alone (FASTSim's)
    has no speed: (NaN, NaN) and its power capped at its maximum."""
    if p[P.POWER_CURVE_ENGINE] > 0.0:
        return np.nan, np.nan, max(min(power_w, p[P.GENERATOR_MAX_POWER_W], p[P.ENGINE_MAX_POWER_W]), 0.0), NO_LIMIT
    power_w = min(power_w, p[P.GENERATOR_MAX_POWER_W], maps.line_power_w[0, -1])
    speed, cells[LINE] = interp1(maps.line_power_w, maps.line_speed_rad_s, power_w, cells[LINE])
    full_load, _, cells[ENGINE_CURVE] = engine.torque_curves(speed, maps.engine_speed_rad_s, maps.engine_full_load_nm,
                                                             maps.engine_closed_throttle_nm,
                                                             p[P.ENGINE_MAX_SPEED_RAD_S] + 1e-9, cells[ENGINE_CURVE])
    torque = max(power_w, 0.0) / speed
    if torque > full_load:
        return speed, full_load, full_load * speed, ENGINE_TORQUE
    return speed, torque, torque * speed, NO_LIMIT


@compiled
def cranking_energy_j(p, maps, cells: np.ndarray) -> float:
    """Electrical energy, J, of one start: the generator, as a motor at its efficiency, spins the
    engine to its cranking speed, ½·J·ω² plus the engine's drag over the angle it turns at its
    rev rate, |T_ct(ω)|·ω²/(2·rev rate) (the crank drivetrain's start, ``crank.motion``). An
    engine known only by its efficiency against power has no inertia or drag data: 0."""
    if p[P.POWER_CURVE_ENGINE] > 0.0:
        return 0.0
    speed = p[P.ENGINE_CRANK_SPEED_RAD_S]
    closed = engine.torque_curves(speed, maps.engine_speed_rad_s, maps.engine_full_load_nm,
                                  maps.engine_closed_throttle_nm, np.inf, cells[ENGINE_CURVE])[1]
    mechanical = 0.5 * p[P.ENGINE_INERTIA_KG_M2] * speed * speed + engine.cranking_drag_j(
        closed, speed, p[P.ENGINE_REV_RATE_RAD_S2])
    return mechanical / p[P.GENERATOR_EFFICIENCY]


@compiled
def start_cranking_w(p, maps, state, dt_s: float, cells: np.ndarray) -> float:
    """The cranking power of a genset switched on in a piece of ``dt_s``, W: a stopped engine's
    cranking energy over the piece (``cranking_energy_j``, priced once), none for a running one."""
    return cranking_energy_j(p, maps, cells) / dt_s if state[S.ENGINE_RUNNING] < 0.5 else 0.0


@compiled
def battery_state(p, maps, soc: float, cells: np.ndarray) -> tuple[float, float, float]:
    """(open-circuit voltage V, discharge and charge resistance Ω) of an Rint battery at this SOC."""
    return battery.rint_state(maps, soc, cells, SOC_CELL)


@compiled
def start_draw(p, cranking_w: float, voc: float, r_discharge: float, dt_s: float) -> tuple[float, float, float]:
    """(power W while it lasts; chemical power W and stored current A over the piece) of a start
    whose cranking ``cranking_w`` is its energy E over a piece of ``dt_s``: drawn over the engine's
    run-up to its cranking speed at its rev rate, t = ω_crank/ω̇, whatever the step, at E/t
    (``battery.event_draw``: I = E/(t·Voc), P_chem = P·(1 + R·I/Voc)), so that neither its current
    nor its I²R loss depends on the step; through a constant-efficiency battery P/η, no current."""
    if cranking_w <= 0.0:
        return 0.0, 0.0, 0.0
    run_up_s = engine.run_up_s(p[P.ENGINE_CRANK_SPEED_RAD_S], p[P.ENGINE_REV_RATE_RAD_S2])
    while_w = cranking_w * dt_s / run_up_s
    if p[P.INTERNAL_RESISTANCE_BATTERY] <= 0.0:
        return while_w, cranking_w / p[P.BATTERY_EFFICIENCY_ONE_WAY], 0.0
    chemical_w, stored_a = battery.event_draw(cranking_w, voc, r_discharge, dt_s, run_up_s)
    return while_w, chemical_w, stored_a


@compiled
def battery_window(p, maps, soc: float, dt_s: float, cranking_w: float,
                   cells: np.ndarray) -> tuple[float, float, float, float, float, float, float, float]:
    """(largest discharge power, largest charge power, both W at the terminals beside a start's
    ``cranking_w``; Voc V, R discharging Ω, R charging Ω; the start's current while it lasts A, its
    chemical power W and stored current A over the piece, ``start_draw``) at this SOC over a piece
    of ``dt_s``. Within the voltage limits and the power limit while the start draws beside it: a
    discharge current of at most I_v − I_start, I_v = (Voc − V_floor)/R the current that puts the
    terminals at their floor. Within the SOC window, whose edge the current, the start's first, may
    at most reach at the piece's end: I_dis ≤ (SOC − SOC_min)·3600·C/dt − I_stored,start,
    I_chg ≤ (SOC_max − SOC)·3600·C/(η_c·dt); a start that takes more than the window holds leaves
    a limit below zero, a charge to give. A constant-efficiency battery (FASTSim 3's) holds its
    window by energy the same way, with no voltages: P_dis ≤ η·((SOC − SOC_min)·E/dt − P_chem,start),
    P_chg ≤ (SOC_max − SOC)·E/(η·dt)."""
    if p[P.INTERNAL_RESISTANCE_BATTERY] <= 0.0:
        eta, capacity = p[P.BATTERY_EFFICIENCY_ONE_WAY], p[P.BATTERY_CAPACITY_J]
        while_w, start_chemical_w, _ = start_draw(p, cranking_w, 0.0, 0.0, dt_s)
        left_w = max(soc - p[P.SOC_MIN], 0.0) * capacity / dt_s - start_chemical_w
        discharge = min(p[P.BATTERY_MAX_POWER_W] - while_w, eta * left_w if left_w >= 0.0 else left_w / eta)
        charge = min(p[P.BATTERY_MAX_POWER_W], max(p[P.SOC_MAX] - soc, 0.0) * capacity / (eta * dt_s))
        return discharge, charge, 0.0, 0.0, 0.0, 0.0, start_chemical_w, 0.0
    voc, r_dis, r_chg = battery_state(p, maps, soc, cells)
    while_w, start_chemical_w, start_stored_a = start_draw(p, cranking_w, voc, r_dis, dt_s)
    coulombs = 3600.0 * p[P.BATTERY_CAPACITY_AH]
    floor_v = max(p[P.BATTERY_MIN_VOLTAGE_V], 0.5 * voc)  # P = (Voc − R·I)·I rises up to I = Voc/2R
    start_a = while_w / voc
    most_a = (voc - floor_v) / r_dis - start_a
    discharge = min((voc - r_dis * most_a) * most_a, p[P.BATTERY_MAX_POWER_W] - while_w)
    out_a = max(soc - p[P.SOC_MIN], 0.0) * coulombs / dt_s - start_stored_a
    if out_a < 0.0:  # the start takes more than the window holds: the rest of the piece charges it back
        in_a = out_a / p[P.BATTERY_COULOMBIC_EFFICIENCY]
        discharge = min(discharge, voc * in_a - r_chg * in_a * in_a)
    elif out_a < 0.5 * voc / r_dis:
        discharge = min(discharge, (voc - r_dis * out_a) * out_a)
    most_in_a = max(p[P.SOC_MAX] - soc, 0.0) * coulombs / (p[P.BATTERY_COULOMBIC_EFFICIENCY] * dt_s)
    charge = min(battery.charge_power_limit(voc, r_chg, p[P.BATTERY_MAX_VOLTAGE_V]), p[P.BATTERY_MAX_POWER_W],
                 (voc + r_chg * most_in_a) * most_in_a)
    return discharge, charge, voc, r_dis, r_chg, start_a, start_chemical_w, start_stored_a


# --- the operating point ---------------------------------------------------------------------

@compiled
def traction(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, state, dt_s: float,
             cells: np.ndarray) -> tuple[float, float, float, float, float, float, bool]:
    """What the traction machine is asked for ``wheel_torque_nm`` at ``wheel_speed_rad_s``, within its
    own curve but whatever the bus can carry: (its speed rad/s, the share of braking it may take,
    the wheel torque it gives N·m, its rotor's inertia power W, its shaft and electrical power W,
    whether its curve binds). Braking, the machine takes its share (FASTSim's blending curve or the
    file's against speed), the friction brakes the rest; at standstill it does no work."""
    ratio = p[P.REDUCTION_RATIO]
    machine_speed = wheel_speed_rad_s * ratio
    share = 1.0
    if wheel_torque_nm < 0.0 and p[P.FADE_BLENDING] > 0.0:  # FASTSim's curve
        share = brakes.regenerative_share(wheel_speed_rad_s * p[P.WHEEL_RADIUS_M], p[P.REGEN_MAX_SHARE],
                                          p[P.REGEN_FADE_A], p[P.REGEN_FADE_B_PER_MPH])
    elif wheel_torque_nm < 0.0:
        share, cells[SHARE] = interp1(maps.regen_speed_mps, maps.regen_share, wheel_speed_rad_s * p[P.WHEEL_RADIUS_M],
                                      cells[SHARE])
    wheel_nm = wheel_torque_nm * share
    loss_nm = 0.0
    if wheel_speed_rad_s > 0.0:
        loss_nm, (cells[7], cells[8]) = transmission.loss_torque(0, wheel_speed_rad_s, wheel_nm,
                                                                 maps.reduction_speed_rad_s, maps.reduction_torque_nm,
                                                                 maps.reduction_loss_nm, (cells[7], cells[8]))
    else:
        wheel_nm = 0.0  # at standstill the machine does no work; the brakes hold the car
    # the rotor, and a mass factor's ratio-dependent part as the inertia it stands for (as in bev)
    inertia = p[P.MACHINE_INERTIA_KG_M2] + p[P.MASS_FACTOR_PER_RATIO_SQUARED] * p[P.MASS_KG] * p[P.WHEEL_RADIUS_M] ** 2
    inertia_w = vehicle.kinetic_change_w(inertia, state[S.MACHINE_SPEED_BEFORE_RAD_S], machine_speed, dt_s)
    shaft_w = transmission.input_torque(wheel_nm, ratio, loss_nm) * machine_speed + inertia_w

    at_limit = False
    if p[P.POWER_CURVE_MACHINE] > 0.0:
        most_w = motor.power_curve_limit_w(p[P.MACHINE_MAX_POWER_W], p[P.MACHINE_MAX_TORQUE_NM], machine_speed)[0]
        if abs(shaft_w) > most_w:
            shaft_w, at_limit = min(max(shaft_w, -most_w), most_w), True
    elif machine_speed > 0.0:
        most_nm, cells[0] = motor.torque_limit(machine_speed, maps.machine_limit_speed_rad_s,
                                               maps.machine_max_torque_nm, cells[0])
        most_w = p[P.MACHINE_TORQUE_SCALE] * most_nm * machine_speed
        if abs(shaft_w) > most_w:
            shaft_w, at_limit = min(max(shaft_w, -most_w), most_w), True
    machine_w = motor.electrical_power(shaft_w, 1.0, machine_efficiency(p, maps, machine_speed, shaft_w, cells))
    return machine_speed, share, wheel_nm, inertia_w, shaft_w, machine_w, at_limit


@compiled
def evaluate(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, u: np.ndarray, state, dt_s: float,
             point: np.ndarray, cells: np.ndarray) -> bool:
    """The operating point for the engine power ``u`` that delivers ``wheel_torque_nm`` at
    ``wheel_speed_rad_s`` (braking: the share the machine may take, the friction brakes the
    rest), written to ``point``. The bus balances: battery terminal power = machine electrical
    + accessories + cranking − generator. Where the battery cannot carry the bus beside a start's
    cranking (``battery_window``), the genset's surplus and then regeneration are cut (charging),
    or traction (discharging): False if a traction request is not delivered (``point`` then holds
    the most that is). The cranking's energy is the piece's, E/dt at the terminals; its current and
    loss are the run-up's (``start_draw``), and the voltage is the lowest of the piece, while the
    start draws beside the bus."""
    clear(point)
    machine_speed, share, wheel_nm, inertia_w, shaft_w, machine_w, at_limit = traction(
        p, maps, wheel_speed_rad_s, wheel_torque_nm, state, dt_s, cells)
    limit, short, reshaped = (MACHINE_TORQUE if at_limit else NO_LIMIT), at_limit, at_limit

    engine_on = u[U.ENGINE_POWER_WATTS] > 0.0
    engine_speed = engine_nm = engine_w = generator_w = cranking_w = 0.0
    if engine_on:
        engine_speed, engine_nm, engine_w, engine_limit = genset_point(p, maps, u[U.ENGINE_POWER_WATTS], cells)
        if engine_limit != NO_LIMIT:
            limit = engine_limit
        generator_w = p[P.GENERATOR_EFFICIENCY] * engine_w
        cranking_w = start_cranking_w(p, maps, state, dt_s, cells)
    accessory = p[P.ACCESSORY_ELECTRICAL_W]
    soc = state[S.SOC]
    discharge_max, charge_max, voc, r_dis, r_chg, start_a, start_chemical_w, start_stored_a = battery_window(
        p, maps, soc, dt_s, cranking_w, cells)
    bus_w = machine_w + accessory - generator_w  # what the battery carries beside a start
    if bus_w < -charge_max:  # the battery cannot take it: less from the genset, then less regeneration
        excess = -charge_max - bus_w
        cut = min(excess, generator_w)
        if engine_on and cut > 0.0:
            engine_w_asked = (generator_w - cut) / p[P.GENERATOR_EFFICIENCY]
            engine_speed, engine_nm, engine_w, _ = genset_point(p, maps, engine_w_asked, cells)
            generator_w = p[P.GENERATOR_EFFICIENCY] * engine_w
        if machine_w < 0.0 and excess > cut:
            machine_w, reshaped = min(machine_w + excess - cut, 0.0), True
        limit = SOC_HIGH if soc + 1e-12 >= p[P.SOC_MAX] else BATTERY_POWER
    elif bus_w > discharge_max and machine_w > 0.0:  # traction cut to what the bus can carry
        machine_w, reshaped = max(discharge_max - accessory + generator_w, 0.0), True
        limit, short = (SOC_LOW if soc <= p[P.SOC_MIN] + 1e-12 else BATTERY_POWER), True
    if reshaped:  # the machine gives less than asked: its shaft, then the wheels, from its electrical power
        target_w = machine_w
        shaft_w = machine_shaft_for(p, maps, machine_speed, machine_w, cells)
        machine_w = motor.electrical_power(shaft_w, 1.0, machine_efficiency(p, maps, machine_speed, shaft_w, cells))
        for _ in range(8):  # never past the bus's limit by the fixed point's last error: a little less instead
            error_w = machine_w - target_w
            if error_w <= 0.0 if target_w >= 0.0 else error_w >= 0.0:
                break
            shaft_w -= 2.0 * error_w
            machine_w = motor.electrical_power(shaft_w, 1.0,
                                               machine_efficiency(p, maps, machine_speed, shaft_w, cells))
        input_nm = (shaft_w - inertia_w) / machine_speed if machine_speed > 0.0 else 0.0
        wheel_nm = wheel_torque_of(p, maps, input_nm, wheel_speed_rad_s, wheel_nm, cells)
    bus_w = machine_w + accessory - generator_w
    if bus_w > discharge_max:  # an empty battery cannot carry the accessories either: they get what it leaves
        accessory = max(discharge_max - machine_w + generator_w, 0.0)
        limit = SOC_LOW if soc <= p[P.SOC_MIN] + 1e-12 else BATTERY_POWER
        bus_w = machine_w + accessory - generator_w
    terminal_w = bus_w + cranking_w

    voltage = current = 0.0
    if p[P.INTERNAL_RESISTANCE_BATTERY] > 0.0:
        bus_a = battery.current(bus_w, voc, r_dis if bus_w > 0.0 else r_chg)
        voltage = voc - (r_dis if bus_w > 0.0 else r_chg) * bus_a - r_dis * start_a
        stored = battery.stored(bus_a, p[P.BATTERY_COULOMBIC_EFFICIENCY]) + start_stored_a
        current = battery.terminal_current(stored, p[P.BATTERY_COULOMBIC_EFFICIENCY])  # what the cells store
        chemical_w = voc * stored
    else:
        chemical_w = battery.constant_efficiency_chemical_power(bus_w, p[P.BATTERY_EFFICIENCY_ONE_WAY]) \
            + start_chemical_w
    fuel_g_s = 0.0
    if engine_on and p[P.POWER_CURVE_ENGINE] > 0.0:
        fuel_g_s, cells[11] = engine.fuel_rate_of_power(engine_w, p[P.ENGINE_MAX_POWER_W], maps.power_fraction,
                                                        maps.power_efficiency, p[P.FUEL_LHV_J_PER_G], cells[11])
    elif engine_on:
        fuel_g_s, (cells[5], cells[6]) = engine.fuel_rate(engine_speed, engine_nm, maps.fuel_speed_rad_s,
                                                          maps.fuel_torque_nm, maps.fuel_rate_g_s, (cells[5], cells[6]))
    fuel_w = fuel_g_s * p[P.FUEL_LHV_J_PER_G]

    if wheel_speed_rad_s <= 0.0:
        mode = STOPPED
    else:
        mode = ELECTRIC if shaft_w >= 0.0 else REGEN
    if engine_on:
        mode += GENSET_STOPPED
    point[Pt.WHEEL_TORQUE_NM] = wheel_nm
    point[Pt.MODE] = mode
    point[Pt.LIMIT] = limit
    point[Pt.FUEL_RATE_G_S] = fuel_g_s
    point[Pt.FUEL_W] = fuel_w
    point[Pt.BATTERY_TERMINAL_W] = terminal_w
    point[Pt.BATTERY_CHEMICAL_W] = chemical_w
    point[Pt.ACCESSORY_W] = accessory
    point[Pt.MACHINE_SPEED_RAD_S] = machine_speed
    point[Pt.MACHINE_TORQUE_NM] = shaft_w / machine_speed if machine_speed > 0.0 else 0.0
    point[Pt.MACHINE_ELECTRICAL_W] = machine_w
    point[Pt.ENGINE_SPEED_RAD_S] = engine_speed
    point[Pt.ENGINE_TORQUE_NM] = engine_nm
    point[Pt.GENERATOR_ELECTRICAL_W] = generator_w
    point[Pt.BATTERY_CURRENT_A] = current
    point[Pt.BATTERY_VOLTAGE_V] = voltage
    point[Pt.REGEN_SHARE] = share
    # braking's share of the charge: what the machine regenerates, as far as the battery takes it and
    # no more than the wheels give up (a rotor's own spin, which the battery gave it, is no braking)
    point[Pt.REGEN_TO_BATTERY_W] = min(max(-machine_w, 0.0), max(-terminal_w, 0.0),
                                       max(-wheel_nm * wheel_speed_rad_s, 0.0))
    point[Pt.ENGINE_LOSS_W] = fuel_w - engine_w
    point[Pt.GENERATOR_LOSS_W] = engine_w - generator_w
    point[Pt.CRANKING_LOSS_W] = cranking_w
    point[Pt.MACHINE_LOSS_W] = machine_w - shaft_w
    point[Pt.REDUCTION_LOSS_W] = shaft_w - inertia_w - wheel_nm * wheel_speed_rad_s
    point[Pt.BATTERY_LOSS_W] = chemical_w - terminal_w
    point[Pt.MACHINE_INERTIA_W] = inertia_w
    point[Pt.BATTERY_ACCESSORY_W] = battery.accessory_share_w(accessory, bus_w)  # a start's draw is the generator's
    return not short or wheel_torque_nm < 0.0


# --- strategies ------------------------------------------------------------------------------

@compiled
def engine_may_switch(p, state, wanted: bool) -> bool:
    """``wanted``, unless the engine switched less than its minimum on or off time ago."""
    return engine.may_switch(wanted, state[S.ENGINE_RUNNING] > 0.5, state[S.TIME_SINCE_SWITCH_S],
                             p[P.ENGINE_MIN_ON_S], p[P.ENGINE_MIN_OFF_S])


# relative: how much more than the battery's shortfall the genset gives, so that round-off never
# leaves the bus a few ulps past the battery's limit (a piece reported short by 1e-12 W)
SHORTFALL_MARGIN = 1e-9


@compiled
def bus_demand_w(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, state, dt_s: float,
                 cells: np.ndarray) -> float:
    """What the bus is asked for, W: the traction machine's electrical power within its own curve
    (``traction``) and the accessories, whatever the battery could carry of it."""
    machine_w = traction(p, maps, wheel_speed_rad_s, wheel_torque_nm, state, dt_s, cells)[5]
    return machine_w + p[P.ACCESSORY_ELECTRICAL_W]


@compiled
def genset_power_w(p, maps, demand_w: float, follows_demand: bool, state, dt_s: float, cells: np.ndarray) -> float:
    """The engine power of a running genset, W, for the bus's demand D (``bus_demand_w``): the
    thermostat's one power genset_min_power_w, or the follower's D/η_gen + c·((lo + hi)/2 − SOC)
    between genset_min_power_w and genset_max_power_w (PTC_SER's cs_min_pwr, cs_max_pwr and
    cs_charge_pwr c); at or below soc_low at least D/η_gen (the
    genset carries the bus); and at least what the battery cannot give beside a start,
    (D − P_dis,max)/η_gen (``battery_window``); all at most the genset's top (``genset_power_range``).
    So the car falls behind only where the genset at its top and the battery together cannot carry
    the bus."""
    soc, eta = state[S.SOC], p[P.GENERATOR_EFFICIENCY]
    power = p[P.GENSET_MIN_POWER_W]
    if follows_demand:
        middle = 0.5 * (p[P.SOC_LOW] + p[P.SOC_HIGH])
        power = min(max(demand_w / eta + p[P.CHARGE_POWER_W] * (middle - soc), power), p[P.GENSET_MAX_POWER_W])
    if soc <= p[P.SOC_LOW]:
        power = max(power, demand_w / eta)
    discharge_max = battery_window(p, maps, soc, dt_s, start_cranking_w(p, maps, state, dt_s, cells), cells)[0]
    power = max(power, (demand_w - discharge_max) / eta * (1.0 + SHORTFALL_MARGIN), 1e-3)
    return min(power, genset_power_range(p, maps)[1])


def strategy_of(follows_demand: bool):
    """A charge-sustaining genset rule on the SOC window (soc_low, soc_high), after ADVISOR's
    series control PTC_SER: the engine starts when the SOC is at or below soc_low, whatever
    its minimum off time, and stops at or above soc_high once on for its minimum on time.

    ``follows_demand`` False, the thermostat (PTC_SER as shipped, cs_min_pwr = cs_max_pwr,
    cs_charge_pwr = 0): only the SOC starts the engine. True, the power follower: the engine also
    starts (after its minimum off time) when the bus asks for more than genset_min_power_w.
    Running, the engine gives ``genset_power_w``, sized from what the bus asks, not from what the
    battery alone could carry of it (at its floor, next to nothing). ``follows_demand`` is a
    constant of the compiled strategy, so each rule caches a strategy of its own."""

    @inlined
    def strategy(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, state, dt_s: float, u: np.ndarray,
                 point: np.ndarray, cells: np.ndarray) -> None:
        soc = state[S.SOC]
        below_high = soc < p[P.SOC_HIGH]
        wanted = state[S.ENGINE_RUNNING] > 0.5 and below_high
        demand_w = 0.0
        if follows_demand:  # the follower starts on the bus's demand too
            demand_w = bus_demand_w(p, maps, wheel_speed_rad_s, wheel_torque_nm, state, dt_s, cells)
            wanted = wanted or (below_high and demand_w > p[P.GENSET_MIN_POWER_W] * p[P.GENERATOR_EFFICIENCY])
        on = soc <= p[P.SOC_LOW] or engine_may_switch(p, state, wanted)
        if on and not follows_demand:  # the thermostat needs the demand only to size a running genset
            demand_w = bus_demand_w(p, maps, wheel_speed_rad_s, wheel_torque_nm, state, dt_s, cells)
        u[U.ENGINE_POWER_WATTS] = genset_power_w(p, maps, demand_w, follows_demand, state, dt_s, cells) if on else 0.0
        evaluate(p, maps, wheel_speed_rad_s, wheel_torque_nm, u, state, dt_s, point, cells)

    return strategy


@compiled
def engine_runs(point: np.ndarray) -> bool:
    """Whether the engine turns at the end of this operating point's step."""
    return point[Pt.MODE] >= GENSET_STOPPED


@compiled
def stored_current(p, point: np.ndarray) -> float:
    """The current the cells give (> 0) or store (< 0) over the point's step, A: what ``advance``
    integrates into an Rint battery's SOC."""
    current = point[Pt.BATTERY_CURRENT_A]
    return battery.stored(current, p[P.BATTERY_COULOMBIC_EFFICIENCY])


@compiled
def soc_rate_of(p, point: np.ndarray) -> float:
    """dSOC/dt over the point's piece, 1/s: from the cells' current (an Rint battery) or their
    chemical power over the pack's energy (a constant-efficiency one), constant within the piece."""
    if p[P.INTERNAL_RESISTANCE_BATTERY] > 0.0:
        return battery.soc_rate(point[Pt.BATTERY_CURRENT_A], p[P.BATTERY_CAPACITY_AH],
                                p[P.BATTERY_COULOMBIC_EFFICIENCY])
    return -point[Pt.BATTERY_CHEMICAL_W] / p[P.BATTERY_CAPACITY_J]


@compiled
def advance(p, maps, state, point: np.ndarray, dt_s: float) -> None:
    """The SOC from the cells' current (an Rint battery) or energy (a constant-efficiency one);
    the machine's speed (its kinetic energy carries over);
    whether the engine runs, and for how long it has been running or stopped."""
    change = soc_rate_of(p, point) * dt_s
    state[S.SOC] = battery.soc_after(state[S.SOC], change, p[P.SOC_MIN], p[P.SOC_MAX])
    state[S.SOC_RATE_PER_S] = change / dt_s
    state[S.MACHINE_SPEED_BEFORE_RAD_S] = point[Pt.MACHINE_SPEED_RAD_S]
    running = 1.0 if engine_runs(point) else 0.0
    state[S.TIME_SINCE_SWITCH_S] = engine.time_in_state(state[S.TIME_SINCE_SWITCH_S], state[S.ENGINE_RUNNING] > 0.5,
                                                        running > 0.5, dt_s)
    state[S.ENGINE_RUNNING] = running


def initial_state(parameters: np.ndarray, speed_mps: float) -> np.ndarray:
    """The battery at its initial SOC, the machine turning with the car, the engine stopped
    (ADVISOR PTC_SER: cs_fc_init_state = 0) as long as it may be."""
    machine_speed = speed_mps / parameters[P.WHEEL_RADIUS_M] * parameters[P.REDUCTION_RATIO]
    return np.array([parameters[P.SOC_INITIAL], machine_speed, 0.0, parameters[P.ENGINE_MIN_OFF_S], 0.0])


def recharge_efficiency(parameters: np.ndarray) -> float:
    """Cell energy restored per unit of wall (AC) energy for a plug-in (one with a charger): the
    charger's efficiency times the battery's on the way in (as ``bev``); NaN for a car not
    charged from the grid."""
    if parameters[P.CHARGER_EFFICIENCY] <= 0.0:
        return float("nan")
    battery_in = (parameters[P.BATTERY_COULOMBIC_EFFICIENCY] if parameters[P.INTERNAL_RESISTANCE_BATTERY] > 0.0
                  else parameters[P.BATTERY_EFFICIENCY_ONE_WAY])
    return parameters[P.CHARGER_EFFICIENCY] * battery_in


# --- the controls an optimiser chooses among (``optimal/``) ------------------------------------

boundary = no_boundary  # no choice of this topology jumps with speed within a step


@compiled
def candidate_count(p, maps, splits: int) -> int:
    """``splits`` engine powers, and the engine off."""
    return splits + 1


# An engine known only by its efficiency against power is offered down to this share of its
# maximum: below it FASTSim's curves fall towards zero efficiency.
LOWEST_CURVE_POWER_SHARE = 0.05


@compiled
def genset_power_range(p, maps) -> tuple[float, float]:
    """(lowest, highest) engine power an optimiser offers, W: the best-efficiency line's from
    its lowest power to its top within the generator's limit (``genset_point``); an engine
    known only by its efficiency against power, from ``LOWEST_CURVE_POWER_SHARE`` of its
    maximum to its maximum within the generator's."""
    if p[P.POWER_CURVE_ENGINE] > 0.0:
        highest = min(p[P.ENGINE_MAX_POWER_W], p[P.GENERATOR_MAX_POWER_W])
        return LOWEST_CURVE_POWER_SHARE * highest, highest
    return maps.line_power_w[0, 0], min(maps.line_power_w[0, -1], p[P.GENERATOR_MAX_POWER_W])


@compiled
def candidate(p, maps, wheel_speed_rad_s: float, gear: int, c: int, splits: int, u: np.ndarray,
              cells: np.ndarray) -> None:
    """The ``c``-th control into ``u``: the engine's power an even share of
    ``genset_power_range`` from its lowest to its highest; the last one the engine off. No gear:
    ``gear`` is ignored."""
    if c >= splits:
        u[U.ENGINE_POWER_WATTS] = 0.0
        return
    lowest, highest = genset_power_range(p, maps)
    u[U.ENGINE_POWER_WATTS] = lowest + (highest - lowest) * c / max(splits - 1, 1)


@compiled
def stage_state(p, maps, wheel_start_rad_s: float, previous_gear: int, running: bool, u: np.ndarray,
                state: np.ndarray) -> None:
    """The state a step starts from, for an optimiser that tracks only SOC and whether the
    engine runs: the engine running or stopped (a stopped one is cranked if ``u`` starts it, as
    in the forward loop), long enough ago that its minimum on and off times never bind; the
    machine turning at the wheels' speed at the step's start (the forward loop's is the last
    step's mean speed, so the DP prices the change of the machine's kinetic energy from the
    step's start instead); SOC at the run's initial one (the optimiser works out the battery's
    response at every SOC itself)."""
    state[S.SOC] = p[P.SOC_INITIAL]
    state[S.MACHINE_SPEED_BEFORE_RAD_S] = wheel_start_rad_s * p[P.REDUCTION_RATIO]
    state[S.ENGINE_RUNNING] = 1.0 if running else 0.0
    state[S.TIME_SINCE_SWITCH_S] = np.inf
    state[S.SOC_RATE_PER_S] = 0.0


@compiled
def threshold_time_s(p, soc: float, soc_rate_per_s: float, running: bool, dt_s: float) -> float:
    """The time, s, at which a SOC moving at ``soc_rate_per_s`` reaches the threshold that switches
    the genset, t = (threshold − SOC)/(dSOC/dt): down to ``soc_low`` with it stopped, up to
    ``soc_high`` with it running; NaN if not within (0, ``dt_s``)."""
    threshold = p[P.SOC_HIGH] if running else p[P.SOC_LOW]
    time_s = (threshold - soc) / soc_rate_per_s if soc_rate_per_s != 0.0 else np.nan
    return time_s if 0.0 < time_s < dt_s else np.nan


@compiled
def threshold_share(p, maps, state, v: float, v_next: float, dt_s: float) -> float:
    """The share of the step at which the SOC, moving at the rate of the piece before, reaches
    the threshold that switches the genset (``threshold_time_s``); NaN if it does not within the
    step. A switch is decided at a piece's start, so without the cut it would come up to a step
    late. Only a prediction, cheap: the piece's own rate, which may differ (the car accelerates,
    brakes), is checked once the piece is evaluated (``threshold_crossing_s``)."""
    return threshold_time_s(p, state[S.SOC], state[S.SOC_RATE_PER_S], state[S.ENGINE_RUNNING] > 0.5, dt_s) / dt_s


@compiled
def threshold_crossing_s(p, maps, state, point: np.ndarray, dt_s: float, v: float, v_next: float, aim: float,
                         grade: float, spare_point, spare_u, saved, cells) -> float:
    """The time, s, into an evaluated piece of ``dt_s`` at which its own SOC rate (constant within
    it, ``soc_rate_of``) takes the SOC to the genset's threshold for the engine as the piece runs
    it (``threshold_time_s``), NaN if not within it: the loop then ends the piece there, so that
    the genset switches where the SOC reaches the threshold whatever the step. (At 1 s on HWFET
    the piece before had drawn less: the SOC crossed 0.40 within the step at 668 s, the engine
    started at 669 s, 1.04 % less fuel than at 0.01 s.)"""
    return threshold_time_s(p, state[S.SOC], soc_rate_of(p, point), engine_runs(point), dt_s)


@compiled
def rules_boundary(p, maps, state, v: float, v_next: float, dt_s: float) -> float:
    """The first share of the step at which the genset's SOC threshold is reached
    (``threshold_share``) or its minimum on or off time runs out, NaN if none."""
    return crank.earliest(threshold_share(p, maps, state, v, v_next, dt_s),
                          engine.switch_share(state[S.ENGINE_RUNNING] > 0.5, state[S.TIME_SINCE_SWITCH_S],
                                              p[P.ENGINE_MIN_ON_S], p[P.ENGINE_MIN_OFF_S], dt_s))


# Does a fuel figure need its battery brought back to where it began (SOC correction)?
CHARGE_SUSTAINING = True
STRATEGIES = {name: compile_strategy(DECLARATION, strategy_of(follows), rules_boundary, advance,
                                     crossing=threshold_crossing_s)
              for name, follows in (("thermostat", False), ("power_follower", True))}
