"""The Honda IMA parallel hybrid: engine and electric machine on one crankshaft (the crank
drivetrain, ``crank.py``), a launch clutch, a 5-speed manual gearbox, the wheels; the machine
draws from and charges a battery (Voc(SOC) behind R(SOC)); the accessories are electrical.

The control is (gear, engine on, machine torque): the strategy chooses the machine's torque
and whether the engine runs, the engine fills the rest of the torque the wheels ask, within
its curves. With the engine stopped the crank stands and the machine with it: the car coasts
declutched. A restart is cranked by the machine from the battery (``crank.motion``). Two
strategies, each compiled with the loop: the thesis's rules and Honda's IMA split as ADVISOR
fitted it (``STRATEGIES``).
"""

from __future__ import annotations

import numpy as np

from ..components import battery, engine, motor
from ..jit import compiled, inlined
from . import crank
from .crank import CRANK_LIMITS, CRANK_MODES, CRANK_PARAMETERS, CRANK_POINT, CRANK_STATE
from .declaration import Declaration
from .loop import clear, compile_strategy, road_load


# the crank's tables, then the machine's (the grid of its torque curve, the curve, the grids of its
# efficiency map, the map [speed, torque]) and the battery's (the SOC grid, Voc and the two R)
Maps = crank.crank_maps(__name__, "motor_limit_speed_rad_s", "motor_max_torque_nm", "motor_speed_rad_s",
                        "motor_torque_nm", "motor_efficiency", "battery_soc", "battery_open_circuit_v",
                        "battery_discharge_resistance_ohm", "battery_charge_resistance_ohm")


THESIS_RULES = ("engine_rated_power_w", "motor_rated_power_w", "assist_min_throttle", "regen_min_speed_mps",
                "regen_min_brake")
HONDA_IMA = ("assist_torque_threshold_nm", "assist_min_fraction", "assist_slope", "assist_max_fraction",
             "regen_torque_threshold_nm", "regen_slope", "regen_max_fraction", "engine_off_below_speed_mps",
             "charge_below_soc", "charge_torque_per_soc_nm", "warm_fraction_of_thermostat",
             "full_assist_above_engine_load", "assist_min_acceleration_mps2", "idle_stop_allowed")
DECLARATION = crank.extends_crank(Declaration(
    kind="ima_parallel", module=__name__,
    parameters=CRANK_PARAMETERS + (
        "motor_torque_scale", "battery_capacity_ah", "battery_coulombic_efficiency", "battery_min_voltage_v",
        "battery_max_voltage_v", "soc_initial", "accessory_electrical_w", "soc_low", "soc_high", "engine_min_on_s",
        "engine_min_off_s") + THESIS_RULES + HONDA_IMA,
    point=CRANK_POINT + ("motor_torque_nm", "motor_electrical_w", "battery_current_a", "battery_voltage_v",
                         "motor_loss_w", "battery_loss_w", "cranking_w", "battery_accessory_w"),
    state=CRANK_STATE + ("soc", "engine_running", "time_since_switch_s"),
    modes=CRANK_MODES + ("idle_stop", "assist", "charge", "regen"),
    limits=CRANK_LIMITS + ("motor_torque", "battery_power", "soc_low", "soc_high"),
    controls=("gear", "engine_on", "motor_torque_nm"),
    engine_on_modes=("idle", "launch", "drive", "fuel_cut", "assist", "charge", "regen"),
    internal_flows=("motor_electrical_w", "cranking_w", "battery_accessory_w"),
), Maps)
P, Pt, S, U = DECLARATION.P, DECLARATION.Pt, DECLARATION.S, DECLARATION.U
IDLE_STOP, ASSIST, CHARGE, REGEN = (DECLARATION.modes.index(m) for m in ("idle_stop", "assist", "charge", "regen"))
MOTOR_TORQUE, BATTERY_POWER, SOC_LOW, SOC_HIGH = (DECLARATION.limits.index(m) for m in
                                                  ("motor_torque", "battery_power", "soc_low", "soc_high"))
# warm-start cells after the crank's six: the machine's torque curve and map (2), the battery's SOC,
# and the machine's curve and map (2) as it cranks the engine
MOTOR_LIMIT_CELL, MOTOR_MAP_CELLS, SOC_CELL, CRANKING_CELLS = 6, (7, 8), 9, 10
CELLS = 13
TORQUE_FOR_POWER_ITERATIONS = 12  # the map's efficiency changes little with torque: a few settle it


@inlined
def motor_torque_limit(p, maps, speed_rad_s: float, cells: np.ndarray) -> float:
    """The machine's largest torque at this crank speed, N·m, times its torque scale."""
    limit, cells[MOTOR_LIMIT_CELL] = motor.torque_limit(speed_rad_s, maps.motor_limit_speed_rad_s,
                                                        maps.motor_max_torque_nm, cells[MOTOR_LIMIT_CELL])
    return p[P.MOTOR_TORQUE_SCALE] * limit


@inlined
def machine_curve(p, maps) -> tuple:
    """The machine's torque curve as the crank reads it (``crank.motion``): grid, torque, scale."""
    return maps.motor_limit_speed_rad_s, maps.motor_max_torque_nm, p[P.MOTOR_TORQUE_SCALE]


@inlined
def motor_efficiency(p, maps, speed_rad_s: float, torque_nm: float, cells: np.ndarray) -> float:
    """Efficiency of the torque-scaled machine: its map read at the same fraction of its torque
    (ADVISOR's mc_trq_scale convention), so a scaled machine keeps the map's shape."""
    speed_cell, torque_cell = MOTOR_MAP_CELLS
    eta, (cells[speed_cell], cells[torque_cell]) = motor.efficiency(
        speed_rad_s, torque_nm / p[P.MOTOR_TORQUE_SCALE], maps.motor_speed_rad_s, maps.motor_torque_nm,
        maps.motor_efficiency, (cells[speed_cell], cells[torque_cell]))
    return eta


@inlined
def battery_state(p, maps, soc: float, cells: np.ndarray) -> tuple[float, float, float]:
    """(open-circuit voltage V, discharge and charge resistance Ω) at this SOC."""
    return battery.rint_state(maps, soc, cells, SOC_CELL)


@compiled
def torque_for_electrical_power(p, maps, electrical_w: float, speed_rad_s: float, eta: float,
                                cells: np.ndarray) -> float:
    """The machine's torque, N·m, that draws (> 0) or gives (< 0) ``electrical_w`` at this
    speed: solved with the efficiency ``eta`` of the torque first asked, then again with the
    efficiency where the machine ends (far apart near zero torque, where the map falls) until
    the torque settles: a power limit, such as the SOC window's, must hold to round-off."""
    torque = motor.torque_for_electrical_power(electrical_w, speed_rad_s, eta)
    for _ in range(TORQUE_FOR_POWER_ITERATIONS):
        if torque == 0.0:
            break
        previous = torque
        torque = motor.torque_for_electrical_power(electrical_w, speed_rad_s,
                                                   motor_efficiency(p, maps, speed_rad_s, torque, cells))
        if abs(torque - previous) <= 1e-12 * abs(torque):
            break
    return torque


@inlined
def limited_motor_torque(p, maps, torque_nm: float, speed_rad_s: float, soc: float, other_w: float,
                         open_circuit_v: float, r_discharge: float, r_charge: float, window_discharge_w: float,
                         window_charge_w: float, cells: np.ndarray) -> tuple[float, int]:
    """A torque request capped by the machine's curve, the SOC window (no assist at its floor, no
    charge at its ceiling, and no more than the terminal powers that would cross it within the
    step, ``window_…_w``) and the battery's power limits, the battery also carrying ``other_w``
    (accessories, cranking). Returns (N·m, limit)."""
    limit = crank.NO_LIMIT
    if speed_rad_s <= 0.0:
        return 0.0, limit
    most = motor_torque_limit(p, maps, speed_rad_s, cells)
    if abs(torque_nm) > most:
        torque_nm, limit = min(max(torque_nm, -most), most), MOTOR_TORQUE
    if torque_nm > 0.0 and soc <= p[P.SOC_LOW]:
        return 0.0, SOC_LOW
    if torque_nm < 0.0 and soc >= p[P.SOC_HIGH]:
        return 0.0, SOC_HIGH
    if torque_nm == 0.0:
        return 0.0, limit
    eta = motor_efficiency(p, maps, speed_rad_s, torque_nm, cells)
    terminal_w = motor.electrical_power(torque_nm, speed_rad_s, eta) + other_w
    discharge_max = battery.discharge_power_limit(open_circuit_v, r_discharge, p[P.BATTERY_MIN_VOLTAGE_V])
    charge_max = battery.charge_power_limit(open_circuit_v, r_charge, p[P.BATTERY_MAX_VOLTAGE_V])
    if terminal_w > min(discharge_max, window_discharge_w):
        binding = BATTERY_POWER if discharge_max <= window_discharge_w else SOC_LOW
        most_w = min(discharge_max, window_discharge_w) - other_w
        torque = torque_for_electrical_power(p, maps, most_w, speed_rad_s, eta, cells)
        # an assist is cut back to none at most; a machine already generating at the SOC floor
        # (for the accessories) generates what the battery cannot give, within its curve
        return (max(torque, -most) if torque_nm < 0.0 and binding == SOC_LOW else max(torque, 0.0)), binding
    if terminal_w < -min(charge_max, window_charge_w):
        binding = BATTERY_POWER if charge_max <= window_charge_w else SOC_HIGH
        most_w = -min(charge_max, window_charge_w) - other_w
        return min(torque_for_electrical_power(p, maps, most_w, speed_rad_s, eta, cells), 0.0), binding
    return torque_nm, limit


@compiled
def accessories_charge_nm(p, maps, motor_nm: float, speed_rad_s: float, short_w: float, cells: np.ndarray) -> float:
    """Of a generating ``motor_nm``, the part, N·m (≤ 0), that gives the ``short_w`` the battery
    cannot (the accessories and a restart's cranking at its floor); 0 if it gives it all."""
    if short_w <= 0.0 or motor_nm >= 0.0 or speed_rad_s <= 0.0:
        return 0.0
    eta = motor_efficiency(p, maps, speed_rad_s, motor_nm, cells)
    return max(motor_nm, torque_for_electrical_power(p, maps, -short_w, speed_rad_s, eta, cells))


@inlined
def evaluate(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, u: np.ndarray, state, dt_s: float,
             point: np.ndarray, cells: np.ndarray) -> bool:
    """The operating point for the control ``u`` (gear, engine on, machine torque) that delivers
    ``wheel_torque_nm`` at ``wheel_speed_rad_s``, written to ``point``: the machine gives its
    torque within its curve and the battery's limits, the engine the rest within its own; False
    if they cannot deliver a traction request (``point`` then holds the most they can)."""
    clear(point)
    gear = int(u[U.GEAR]) - 1
    m = crank.motion(p, maps, wheel_speed_rad_s, wheel_torque_nm, gear, u[U.ENGINE_ON] > 0.5, u[U.MOTOR_TORQUE_NM],
                     machine_curve(p, maps), state, dt_s, cells)
    crank_speed = 0.5 * (m.start_rad_s + m.end_rad_s)
    soc = state[S.SOC]
    voc, r_dis, r_chg = battery_state(p, maps, soc, cells)
    cranking_eta = cranking_efficiency(p, maps, cells) if m.cranking_w > 0.0 else 1.0
    cranking_electrical_w = m.cranking_w / cranking_eta
    # a restart's draw lasts the crank's run-up to idle, not the step (battery.event_draw)
    cranking_chemical_w, cranking_stored = battery.event_draw(cranking_electrical_w, voc, r_dis, dt_s,
                                                              crank.run_up_s(p))
    other_w = p[P.ACCESSORY_ELECTRICAL_W] + cranking_electrical_w
    request = u[U.MOTOR_TORQUE_NM]
    if m.mode == crank.IDLE:
        request = min(request, 0.0)  # declutched: the machine can only load the engine
    window_discharge, window_charge = battery.soc_window_power_limits(
        soc, p[P.SOC_LOW], p[P.SOC_HIGH], p[P.BATTERY_CAPACITY_AH], p[P.BATTERY_COULOMBIC_EFFICIENCY], voc, r_dis,
        r_chg, dt_s)
    # the window counts a restart's draw as the cells give it, its brief high current's loss too:
    # counted as a steady draw, a restart with assist at the floor took SOC 4e-5 below it
    window_discharge -= cranking_chemical_w - cranking_electrical_w
    motor_nm, motor_limit = limited_motor_torque(p, maps, request, crank_speed, soc, other_w, voc, r_dis, r_chg,
                                                 window_discharge, window_charge, cells)
    kept_nm = accessories_charge_nm(p, maps, motor_nm, crank_speed, other_w - window_discharge, cells)
    feasible, motor_nm = crank.operating_point(p, maps, wheel_speed_rad_s, wheel_torque_nm, gear, m, motor_nm,
                                               kept_nm, state, dt_s, point, cells)
    eta = motor_efficiency(p, maps, crank_speed, motor_nm, cells) if motor_nm != 0.0 else 1.0
    motor_w = motor.electrical_power(motor_nm, crank_speed, eta) + cranking_electrical_w
    # a battery at its floor cannot carry the accessories either: they get what the window leaves
    accessory_w = min(p[P.ACCESSORY_ELECTRICAL_W], max(window_discharge - motor_w, 0.0))
    terminal_w = motor_w + accessory_w
    steady_w = terminal_w - cranking_electrical_w
    current = battery.current(steady_w, voc, r_dis if steady_w > 0.0 else r_chg)
    stored = battery.stored(current, p[P.BATTERY_COULOMBIC_EFFICIENCY])
    voltage = voc - (r_dis if steady_w > 0.0 else r_chg) * current
    stored += cranking_stored
    current = battery.terminal_current(stored, p[P.BATTERY_COULOMBIC_EFFICIENCY])  # what the cells store
    chemical_w = voc * stored

    mode = int(point[Pt.MODE])
    if mode == crank.ENGINE_OFF and wheel_speed_rad_s <= 0.0:
        mode = IDLE_STOP
    elif mode != crank.ENGINE_OFF and motor_nm > 0.0:
        mode = ASSIST
    elif mode != crank.ENGINE_OFF and motor_nm < 0.0:
        mode = REGEN if wheel_torque_nm < 0.0 else CHARGE
    if point[Pt.LIMIT] == crank.NO_LIMIT:
        point[Pt.LIMIT] = motor_limit if accessory_w == p[P.ACCESSORY_ELECTRICAL_W] else SOC_LOW
    point[Pt.MODE] = mode
    point[Pt.ACCESSORY_W] += accessory_w  # the electrical loads beside the belt's (crank.operating_point)
    point[Pt.BATTERY_TERMINAL_W] = terminal_w
    point[Pt.BATTERY_CHEMICAL_W] = chemical_w
    point[Pt.MOTOR_TORQUE_NM] = motor_nm
    point[Pt.MOTOR_ELECTRICAL_W] = motor_w
    point[Pt.BATTERY_CURRENT_A] = current
    point[Pt.BATTERY_VOLTAGE_V] = voltage
    point[Pt.MOTOR_LOSS_W] = motor_w - motor_nm * crank_speed - m.cranking_w
    point[Pt.BATTERY_LOSS_W] = chemical_w - terminal_w
    point[Pt.CRANKING_W] = m.cranking_w
    point[Pt.BATTERY_ACCESSORY_W] = battery.accessory_share_w(accessory_w, terminal_w)
    return feasible


# --- strategies ------------------------------------------------------------------------------

@inlined
def engine_may_switch(p, state, wanted: bool) -> bool:
    """``wanted``, unless the engine switched less than its minimum on or off time ago."""
    return engine.may_switch(wanted, state[S.ENGINE_RUNNING] > 0.5, state[S.TIME_SINCE_SWITCH_S],
                             p[P.ENGINE_MIN_ON_S], p[P.ENGINE_MIN_OFF_S])


@compiled
def carry_accessories(p, maps, motor_nm: float, speed_rad_s: float, cells: np.ndarray) -> float:
    """At the SOC floor the engine runs and the machine generates at least the accessories'
    power: the torque request made at least that negative."""
    if speed_rad_s <= 0.0:
        return motor_nm
    carry_nm = p[P.ACCESSORY_ELECTRICAL_W] / speed_rad_s
    return min(motor_nm, -carry_nm / motor_efficiency(p, maps, speed_rad_s, -carry_nm, cells))


@inlined
def cranking_efficiency(p, maps, cells: np.ndarray) -> float:
    """The machine's efficiency as it cranks the engine: at its full torque at half idle speed
    (read every step, from cells of its own: with the running point's it had sent their next
    look-up searching)."""
    return motor.efficiency_at_full_torque(0.5 * p[P.ENGINE_IDLE_SPEED_RAD_S], maps.motor_limit_speed_rad_s,
                                           maps.motor_max_torque_nm, maps.motor_speed_rad_s, maps.motor_torque_nm,
                                           maps.motor_efficiency, cells, CRANKING_CELLS)


@inlined
def may_stop(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, gear: int) -> bool:
    """Whether the car's own rules let a running engine stop here (``honda_ima``,
    ``thesis_rules``): at rest; or braking or coasting below the engine-off speed, or where the
    crank would turn below idle. Above, the crank keeps turning, fuel cut, for the machine to
    regenerate through it."""
    speed_mps = wheel_speed_rad_s * p[P.WHEEL_RADIUS_M]
    crank_rad_s = wheel_speed_rad_s * maps.overall_ratios[gear] * p[P.FINAL_DRIVE_SCALE]
    return speed_mps <= 0.0 or (wheel_torque_nm <= 0.0 and (speed_mps < p[P.ENGINE_OFF_BELOW_SPEED_MPS]
                                                            or crank_rad_s < p[P.ENGINE_IDLE_SPEED_RAD_S]))


# How long the accessories draw on a stopped engine's battery before the floor restarts it, s:
# the rest of the step it stopped in and the next one, two of the longest step a run takes (1 s).
# Reckoned over the piece of a step the strategy is asked for, a few milliseconds long where a
# step is cut, the reserve had shrunk to the cranking alone: a 3 kW load on the shipped pack had
# ended UDDS below its floor (0.19996), a 0.05 A·h pack at 0.196.
ACCESSORIES_RESERVE_S = 2.0


@inlined
def restart_soc(p, maps, soc: float, dt_s: float, cells: np.ndarray) -> float:
    """The SOC a restart within a step of ``dt_s`` draws, with the accessories' over
    ``ACCESSORIES_RESERVE_S`` (a stopped engine is restarted a step after SOC comes this near):
    the cranking through the machine, drawn as ``evaluate`` draws it (``battery.event_draw``).
    Within this of its floor the engine is kept running, since it could not be started again."""
    voc, r_discharge, _ = battery_state(p, maps, soc, cells)
    cranking_w = crank.restart_energy_j(p, maps, cells) / cranking_efficiency(p, maps, cells) / dt_s
    _, cranking_a = battery.event_draw(cranking_w, voc, r_discharge, dt_s, crank.run_up_s(p))
    accessories_a = battery.current(p[P.ACCESSORY_ELECTRICAL_W], voc, r_discharge)
    return (cranking_a * dt_s + accessories_a * ACCESSORIES_RESERVE_S) / (3600.0 * p[P.BATTERY_CAPACITY_AH])


@inlined
def stop_floor_soc(p, maps, soc: float, dt_s: float, cells: np.ndarray) -> float:
    """The SOC at or below which the engine runs: its floor and a restart's reserve
    (``restart_soc``). An optimiser keeps it too: adaptive ECMS from SOC 0.201 had left the
    engine stopped at rest below it, and the restart ended UDDS at 0.19955."""
    return p[P.SOC_LOW] + restart_soc(p, maps, soc, dt_s, cells)


def strategy_of(rule):
    """The strategy that uses ``rule`` (engine on?, machine torque, the most torque the rule lets
    the machine give where the engine cannot deliver the rest) with the gear of the schedule
    (``crank.scheduled_gear``; down a gear or more if the powertrain cannot deliver there; why
    the gear changed in the point, ``crank.record_shift``), the
    minimum on and off times, a stopped engine left stopped while the car brakes or coasts, and
    at the SOC floor the engine on, carrying the accessories. ``rule`` is a constant of the
    compiled strategy (numba freezes a closure's variables), so each rule compiles and caches a
    strategy of its own."""

    @inlined
    def decide(p, maps, wheel_speed_rad_s, wheel_torque_nm, gear, floor, state, u, cells) -> float:
        """The rule's control into ``u``; returns the most machine torque it allows, N·m."""
        ratio = maps.overall_ratios[gear] * p[P.FINAL_DRIVE_SCALE]
        wanted, must, motor_nm, most_nm = rule(p, maps, wheel_speed_rad_s, wheel_torque_nm, gear, ratio, state, cells)
        if wheel_torque_nm <= 0.0 and state[S.ENGINE_RUNNING] < 0.5:
            wanted = False  # a stopped engine is not cranked just to brake through it
        engine_on = must or floor or engine_may_switch(p, state, wanted)
        if floor:
            most_nm = motor_nm = carry_accessories(p, maps, motor_nm, max(wheel_speed_rad_s * ratio,
                                                   p[P.ENGINE_IDLE_SPEED_RAD_S]), cells) \
                if p[P.ACCESSORY_ELECTRICAL_W] > 0.0 else motor_nm
        u[U.GEAR], u[U.ENGINE_ON], u[U.MOTOR_TORQUE_NM] = gear + 1, 1.0 if engine_on else 0.0, motor_nm
        return most_nm

    @inlined
    def deliver(p, maps, wheel_speed_rad_s, wheel_torque_nm, gear, floor, state, dt_s, u, point, cells) -> bool:
        """The rule's control in ``gear``, evaluated into ``point``; where the engine cannot
        deliver the rest, the machine at the most the rule allows. Returns whether delivered."""
        most_nm = decide(p, maps, wheel_speed_rad_s, wheel_torque_nm, gear, floor, state, u, cells)
        while True:  # twice at most: one call site, so that evaluate is compiled into it once
            if evaluate(p, maps, wheel_speed_rad_s, wheel_torque_nm, u, state, dt_s, point, cells):
                return True
            if most_nm <= u[U.MOTOR_TORQUE_NM]:
                return False
            u[U.MOTOR_TORQUE_NM] = most_nm

    @inlined
    def kick_down(p, maps, wheel_speed_rad_s, wheel_torque_nm, gear, settled, floor, state, dt_s, u, point,
                  cells) -> None:
        """``gear`` if the powertrain delivers there or the driver may not shift now; else the
        highest lower gear that delivers, or the one that gives the most."""
        best, most = gear, -np.inf
        for candidate in range(gear, -2, -1):  # after the first gear (-1), the best again: one call site
            tried = candidate if candidate >= 0 else best
            if deliver(p, maps, wheel_speed_rad_s, wheel_torque_nm, tried, floor, state, dt_s, u, point, cells) \
                    or not settled or candidate < 0:
                return
            if point[Pt.WHEEL_TORQUE_NM] > most:
                best, most = candidate, point[Pt.WHEEL_TORQUE_NM]

    @inlined
    def strategy(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, state, dt_s: float, u: np.ndarray,
                 point: np.ndarray, cells: np.ndarray) -> None:
        gear, settled, reason = crank.scheduled_gear(p, maps, wheel_speed_rad_s, wheel_torque_nm, state)
        floor = state[S.SOC] <= stop_floor_soc(p, maps, state[S.SOC], dt_s, cells)  # none beyond it
        kick_down(p, maps, wheel_speed_rad_s, wheel_torque_nm, gear, settled, floor, state, dt_s, u, point, cells)
        crank.record_shift(state, gear, reason, point)

    return strategy


@inlined
def thesis_rules(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, gear: int, ratio: float, state,
                 cells: np.ndarray) -> tuple[bool, bool, float, float]:
    """The thesis's power-management controller (its eqs. 1–3 and §4.3), on the pedal positions
    that ask for this wheel torque: PT = T_w/(N·(T_max(ω) + T_m,max(ω))), PB = −F_w/(M·g).

    P_max = P_e,max + P_m,max; P_des = PT·P_max; P_mg = P_des − T_max(ω)·ω. Assist when
    P_mg > 0, PT > 0.5 and gear > 1: T_m = min(P_mg/ω, T_m,max). Regen when P_mg < 0, PT = 0,
    v > 16 km/h and PB > 0.05: T_m = −PB·T_m,max. The engine runs while the car is asked to
    move or turns above idle (below 900 rpm with no throttle it stops). Returns (engine wanted,
    engine required, machine torque N·m, the same: the thesis gives no more where short)."""
    speed = max(wheel_speed_rad_s * ratio, p[P.ENGINE_LAUNCH_SPEED_RAD_S])
    full_load = engine.torque_curves(speed, maps.engine_speed_rad_s, maps.engine_full_load_nm,
                                     maps.engine_closed_throttle_nm, p[P.ENGINE_MAX_SPEED_RAD_S], cells[0])[0]
    motor_max = motor_torque_limit(p, maps, speed, cells)
    throttle = min(max(wheel_torque_nm / (ratio * (full_load + motor_max)), 0.0), 1.0)
    brake = min(max(-wheel_torque_nm / p[P.WHEEL_RADIUS_M] / (p[P.MASS_KG] * p[P.GRAVITY_M_S2]), 0.0), 1.0)
    wanted = wheel_torque_nm > 0.0 or wheel_speed_rad_s * ratio >= p[P.ENGINE_IDLE_SPEED_RAD_S]
    motor_power_w = throttle * (p[P.ENGINE_RATED_POWER_W] + p[P.MOTOR_RATED_POWER_W]) - full_load * speed
    motor_nm = 0.0
    if motor_power_w > 0.0 and throttle > p[P.ASSIST_MIN_THROTTLE] and gear > 0:
        motor_nm = min(motor_power_w / speed, motor_max)
    elif (motor_power_w < 0.0 and throttle == 0.0 and wheel_speed_rad_s * p[P.WHEEL_RADIUS_M] > p[P.REGEN_MIN_SPEED_MPS]
          and brake > p[P.REGEN_MIN_BRAKE]):
        motor_nm = -brake * motor_max
    return wanted, False, motor_nm, motor_nm


@compiled
def acceleration_asked(p, speed_mps: float, wheel_torque_nm: float) -> float:
    """(T_w/r − R_x − B·v − D_a)/M, m/s²: the wheel force asked beyond the flat road's steady load,
    per kg of the car: its acceleration (its rotating parts' share aside) plus g·sin θ on a grade.
    Zero at a steady speed on the flat."""
    rolling_n, aerodynamic_n, _ = road_load(p, speed_mps, 0.0)
    return (wheel_torque_nm / p[P.WHEEL_RADIUS_M] - rolling_n - aerodynamic_n) / p[P.MASS_KG]


@inlined
def honda_ima(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, gear: int, ratio: float, state,
              cells: np.ndarray) -> tuple[bool, bool, float, float]:
    """Honda's IMA torque split as ADVISOR fitted it to NREL/ANL tests (PTC_INSIGHT), on the
    torque asked at the crankshaft, T_dl = T_w/N (negative to brake).

    Assist above 25 N·m of T_dl, except in first gear and while the car is not accelerating or
    climbing (``acceleration_asked`` at most ``assist_min_acceleration_mps2``: ADVISOR's account
    of the test data, "when accelerating, based on the torque and rate of acceleration, the
    electric motor assists"; Honda: the engine alone at cruise): T_m = T_dl/11, kept between
    0.129 and 0.32 of the machine's maximum; under heavy acceleration, where T_dl exceeds
    ``full_assist_above_engine_load`` of the engine's full-load torque, the machine's maximum
    (Honda's Insight owner's manual, "Acceleration / Assist Mode": partial assist under light
    acceleration, full capacity under heavy acceleration); the machine's maximum too wherever
    the engine at full load cannot give the rest (the gearbox's loss and the crank's inertia
    make that a little below T_dl), and no charging where the engine has nothing to spare.
    Regen below −15 N·m:
    T_m = 0.7·T_dl, up to the machine's maximum, not below 10 mph. Below ``charge_below_soc``
    the engine also drives the machine as a generator with a torque proportional to the SOC
    deficit (ADVISOR's parallel charge rule, PTC_PAR ``cs_charge_trq``), out of the torque the
    engine has to spare. The engine stops with the car, and declutches and stops when
    decelerating below 4.5 m/s, once warm; it runs while cold, at the SOC floor, or with the
    climate control in its full-auto mode (insightcentral.net's Insight encyclopedia, "Climate
    Control System": idle stop does not take place when the system wishes to run the A/C
    compressor; in "Econ" mode it does). Returns (engine wanted, engine required, machine
    torque N·m, the most machine torque where short, N·m)."""
    v = wheel_speed_rad_s * p[P.WHEEL_RADIUS_M]
    crank_speed = max(wheel_speed_rad_s * ratio, p[P.ENGINE_IDLE_SPEED_RAD_S])
    motor_max = motor_torque_limit(p, maps, crank_speed, cells)
    driveline_nm = wheel_torque_nm / ratio
    soc = state[S.SOC]
    warm = state[S.ENGINE_TEMPERATURE_C] >= p[P.WARM_FRACTION_OF_THERMOSTAT] * p[P.THERMOSTAT_C]
    must = not warm or p[P.IDLE_STOP_ALLOWED] <= 0.0  # cold, or the climate control wants its compressor
    decelerating = wheel_torque_nm <= 0.0
    wanted = wheel_torque_nm > 0.0 or (v > 0.0 and not (decelerating and v < p[P.ENGINE_OFF_BELOW_SPEED_MPS]))
    if wanted and decelerating and wheel_speed_rad_s * ratio < p[P.ENGINE_IDLE_SPEED_RAD_S] and soc > p[P.SOC_LOW]:
        wanted = False  # would only idle: stop instead
    full_load = 0.0  # read only where a rule below uses it: a traction request, or charging
    if driveline_nm >= 0.0:
        full_load = engine.torque_curves(crank_speed, maps.engine_speed_rad_s, maps.engine_full_load_nm,
                                         maps.engine_closed_throttle_nm, p[P.ENGINE_MAX_SPEED_RAD_S], cells[0])[0]
    motor_nm = 0.0
    if driveline_nm > p[P.FULL_ASSIST_ABOVE_ENGINE_LOAD] * full_load and gear > 0:
        motor_nm = motor_max  # heavy acceleration: the machine at its full capacity
    elif (driveline_nm > p[P.ASSIST_TORQUE_THRESHOLD_NM] and gear > 0
          and acceleration_asked(p, v, wheel_torque_nm) > p[P.ASSIST_MIN_ACCELERATION_MPS2]):
        motor_nm = min(max(p[P.ASSIST_SLOPE] * driveline_nm, p[P.ASSIST_MIN_FRACTION] * motor_max),
                       p[P.ASSIST_MAX_FRACTION] * motor_max, driveline_nm)
    elif driveline_nm < p[P.REGEN_TORQUE_THRESHOLD_NM] and v >= p[P.REGEN_MIN_SPEED_MPS]:
        motor_nm = -min(p[P.REGEN_SLOPE] * -driveline_nm, p[P.REGEN_MAX_FRACTION] * motor_max)
    elif driveline_nm >= 0.0 and soc < p[P.CHARGE_BELOW_SOC]:
        spare_nm = full_load - driveline_nm  # the engine charges with what it has to spare, not with the wheels' torque
        motor_nm = -min(p[P.CHARGE_TORQUE_PER_SOC_NM] * (p[P.CHARGE_BELOW_SOC] - soc),
                        p[P.ASSIST_MAX_FRACTION] * motor_max, max(spare_nm, 0.0))
    most_nm = motor_nm
    if driveline_nm > 0.0:  # short of the torque asked: no charging, and full assist but in first gear
        most_nm = motor_max if gear > 0 else max(motor_nm, 0.0)
    return wanted, must, motor_nm, max(most_nm, motor_nm)


@inlined
def boundary(p, maps, state, v: float, v_next: float, dt_s: float) -> float:
    """The first share of the step at which a gear or the clutch changes (``crank.crank_boundary``),
    a strategy's speed threshold is crossed (regeneration's lowest speed, Honda's engine-off
    speed) or the engine's minimum on or off time runs out, NaN if none."""
    edge = crank.crossing(v, v_next, p[P.REGEN_MIN_SPEED_MPS], np.nan)
    edge = crank.crossing(v, v_next, p[P.ENGINE_OFF_BELOW_SPEED_MPS], edge)
    share = crank.earliest(crank.speed_share(v, v_next, edge), crank.crank_boundary(p, maps, state, v, v_next, dt_s))
    return crank.earliest(share, engine.switch_share(state[S.ENGINE_RUNNING] > 0.5, state[S.TIME_SINCE_SWITCH_S],
                                                     p[P.ENGINE_MIN_ON_S], p[P.ENGINE_MIN_OFF_S], dt_s))


@inlined
def advance(p, maps, state, point: np.ndarray, dt_s: float) -> None:
    """The crank's state and the engine's temperature (``crank.advance``); the SOC from the
    cells' current; how long the engine has been running or stopped."""
    crank.advance(p, maps, state, point, dt_s)
    change = battery.soc_rate(point[Pt.BATTERY_CURRENT_A], p[P.BATTERY_CAPACITY_AH],
                              p[P.BATTERY_COULOMBIC_EFFICIENCY]) * dt_s
    state[S.SOC] = battery.soc_after(state[S.SOC], change, p[P.SOC_LOW], p[P.SOC_HIGH])
    running = 1.0 if engine_runs(point) else 0.0
    state[S.TIME_SINCE_SWITCH_S] = engine.time_in_state(state[S.TIME_SINCE_SWITCH_S], state[S.ENGINE_RUNNING] > 0.5,
                                                        running > 0.5, dt_s)
    state[S.ENGINE_RUNNING] = running


@compiled
def engine_runs(point: np.ndarray) -> bool:
    """Whether the engine turns at the end of this operating point's step."""
    return point[Pt.MODE] != crank.ENGINE_OFF and point[Pt.MODE] != IDLE_STOP


@compiled
def stored_current(p, point: np.ndarray) -> float:
    """The current the cells give (> 0) or store (< 0) over the point's step, A: what ``advance``
    integrates into the SOC."""
    current = point[Pt.BATTERY_CURRENT_A]
    return battery.stored(current, p[P.BATTERY_COULOMBIC_EFFICIENCY])


# --- the controls an optimiser chooses among (``optimal/``) ------------------------------------

@compiled
def candidate_count(p, maps, splits: int) -> int:
    """In a gear: ``splits`` machine torques with the engine on, and the engine off."""
    return splits + 1


@compiled
def candidate(p, maps, wheel_speed_rad_s: float, gear: int, c: int, splits: int, u: np.ndarray,
              cells: np.ndarray) -> None:
    """The ``c``-th control in ``gear`` (0-based) into ``u``: the engine on and the machine's
    torque an even share from −1 to 1 of its largest at the crank's speed (never below idle);
    the last one the engine off (the crank stands, the machine with it)."""
    u[U.GEAR] = gear + 1
    if c >= splits:
        u[U.ENGINE_ON], u[U.MOTOR_TORQUE_NM] = 0.0, 0.0
        return
    share = -1.0 + 2.0 * c / (splits - 1)
    speed = max(wheel_speed_rad_s * maps.overall_ratios[gear] * p[P.FINAL_DRIVE_SCALE], p[P.ENGINE_IDLE_SPEED_RAD_S])
    u[U.ENGINE_ON], u[U.MOTOR_TORQUE_NM] = 1.0, share * motor_torque_limit(p, maps, speed, cells)


@compiled
def stage_state(p, maps, wheel_start_rad_s: float, previous_gear: int, running: bool, u: np.ndarray,
                state: np.ndarray) -> None:
    """The state a step starts from, for an optimiser that tracks only SOC and whether the
    engine runs, the driver's gears given (the candidate ``u`` changes nothing of it here):
    the wheels at ``wheel_start_rad_s``; the engine
    stopped, or turning with the clutch engaged in ``previous_gear`` (the last step's, 1-based;
    0: none), or at idle where that would turn it slower (at its launch speed if the car was
    moving); SOC and temperature at the run's initial ones (the powertrain's response hardly
    depends on SOC; the optimiser works out the battery's at every SOC itself)."""
    crank_speed = 0.0
    if previous_gear > 0:
        crank_speed = wheel_start_rad_s * maps.overall_ratios[previous_gear - 1] * p[P.FINAL_DRIVE_SCALE]
    engaged = running and crank_speed >= p[P.ENGINE_IDLE_SPEED_RAD_S]
    open_speed = p[P.ENGINE_LAUNCH_SPEED_RAD_S] if wheel_start_rad_s > 0.0 else p[P.ENGINE_IDLE_SPEED_RAD_S]
    state[S.ENGINE_SPEED_BEFORE_RAD_S] = (crank_speed if engaged else open_speed) if running else 0.0
    state[S.WHEEL_SPEED_BEFORE_RAD_S] = wheel_start_rad_s
    state[S.ENGAGED_GEAR] = previous_gear if engaged else 0.0
    state[S.TIME_IN_GEAR_S] = np.inf
    state[S.GEAR_BEFORE] = previous_gear
    state[S.SOC] = p[P.SOC_INITIAL]
    state[S.ENGINE_TEMPERATURE_C] = crank.initial_temperature(p)
    state[S.ENGINE_RUNNING] = 1.0 if running else 0.0
    state[S.TIME_SINCE_SWITCH_S] = np.inf


def initial_state(parameters: np.ndarray, speed_mps: float) -> np.ndarray:
    """The engine idling (warm, unless the run says otherwise), declutched, the battery at its
    initial SOC, the car at the cycle's first speed."""
    crank_state = crank.initial_state(parameters, parameters[P.ENGINE_IDLE_SPEED_RAD_S], speed_mps)
    return np.array([*crank_state, parameters[P.SOC_INITIAL], 1.0, 0.0])


def recharge_efficiency(parameters: np.ndarray) -> float:
    """Not charged from the grid: no wall energy (NaN)."""
    return float("nan")


# Does a fuel figure need its battery brought back to where it began (SOC correction)?
CHARGE_SUSTAINING = True
STRATEGIES = {name: compile_strategy(DECLARATION, strategy, boundary, advance, crank.CRANK_MAX_PIECES,
                                     crossing=crank.gear_crossing(strategy, advance))
              for name, strategy in (("thesis_rules", strategy_of(thesis_rules)),
                                     ("honda_ima", strategy_of(honda_ima)))}
