"""The Toyota Hybrid System (power split): the engine on the planet carrier, the generator MG1 on
the sun, the motor MG2 and the final drive on the ring (``components.planetary``); both machines
on one DC bus with the battery (Voc(SOC) behind R(SOC)); the accessories are electrical.

The ring turns with the wheels; the engine's speed is a choice, not fixed by them: MG1's speed
follows from the Willis equation, within its speed limit. The control u is (engine on, engine
power): a running engine sits on its best-efficiency line (``line_speed_rad_s`` against power,
computed at load time from its fuel map within its torque curve), MG1 holds the engine's
reaction torque on the sun, the ring gets Zr/(Zs + Zr) of the engine's torque and MG2 the rest
of what the wheels ask. Braking, MG2 regenerates the blended share of the request (ADVISOR's
driveline braking fraction against speed), the friction brakes the rest.

Rotating energy (``spinning``): a start or a stop of the engine is an event priced whatever the
step (the change of the engine's and MG1's ½·J·ω², and a start's drag over the angle it turns,
supplied by MG1 from the battery; a stopping flywheel's energy goes into the engine's friction);
the running engine's speed moves along its line at a bounded rate, MG1 supplying or taking the
change; with the engine standing MG1 turns with the ring, which carries its inertia. A machine
beyond its speed limit gives no torque.

The SOC window (the strategy's, within the pack's) bounds every step: where the battery cannot
carry what MG1 would spin even with MG2 cut to none, the engine's speed change is slowed or its
start or stop put off (``within_window``), and the strategy keeps the engine on where a later
start would find the battery short (``start_later_short``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..components import battery, engine, motor, planetary, transmission, vehicle
from ..components.interpolation import interp1
from ..jit import called, compiled, inlined
from . import crank
from .declaration import Declaration
from .loop import clear, compile_strategy, level_road_force

TOYOTA_RULES = ("soc_low", "soc_high", "soc_target", "electric_launch_speed_mps", "engine_off_below_power_w",
                "engine_must_run_below_soc", "charge_power_per_soc_w", "engine_min_on_s", "engine_min_off_s",
                "engine_speed_rate_rad_s2")
DECLARATION = Declaration(
    kind="power_split", module=__name__,
    parameters=("sun_teeth", "ring_teeth", "final_drive_ratio", "final_drive_efficiency", "engine_idle_speed_rad_s",
                "engine_max_speed_rad_s", "engine_inertia_kg_m2", "engine_rev_rate_rad_s2", "fuel_lhv_j_per_g",
                "generator_inertia_kg_m2", "generator_max_speed_rad_s", "motor_inertia_kg_m2", "motor_max_speed_rad_s",
                "battery_capacity_ah", "battery_coulombic_efficiency", "battery_min_voltage_v",
                "battery_max_voltage_v", "soc_min", "soc_max", "soc_initial", "accessory_electrical_w")
    + TOYOTA_RULES,
    point=("engine_speed_rad_s", "engine_torque_nm", "engine_loss_w", "generator_speed_rad_s",
           "generator_torque_nm", "generator_electrical_w", "generator_loss_w", "motor_speed_rad_s",
           "motor_torque_nm", "motor_electrical_w", "motor_loss_w", "battery_current_a",
           "battery_stored_current_a", "battery_voltage_v", "battery_loss_w", "regen_share", "final_drive_loss_w",
           "ring_inertia_w", "spin_inertia_w", "cranking_w", "battery_accessory_w"),
    state=("soc", "engine_speed_before_rad_s", "generator_speed_before_rad_s", "motor_speed_before_rad_s",
           "engine_running", "time_since_switch_s", "soc_rate_per_s"),
    modes=("stopped", "electric", "regen", "hybrid", "hybrid_braking", "standstill_charge"),
    limits=("none", "motor_torque", "generator_speed", "engine_power", "battery_power", "soc_low", "soc_high",
            "motor_speed"),
    controls=("engine_on", "engine_power_kw"),
    engine_on_modes=("hybrid", "hybrid_braking", "standstill_charge"),
    internal_flows=("generator_electrical_w", "motor_electrical_w", "cranking_w", "battery_accessory_w"),
)
P, Pt, S, U = DECLARATION.P, DECLARATION.Pt, DECLARATION.S, DECLARATION.U
STOPPED, ELECTRIC, REGEN, HYBRID, HYBRID_BRAKING, STANDSTILL_CHARGE = range(6)
NO_LIMIT, MOTOR_TORQUE, GENERATOR_SPEED, ENGINE_POWER, BATTERY_POWER, SOC_LOW, SOC_HIGH, MOTOR_SPEED = range(8)
# warm-start cells: engine curve, fuel map (2), best line, MG1 curve and map (2), MG2 curve and
# map (2), battery SOC, regenerative share, MG1's curve and map (2) as it cranks, the engine's curve at idle
CELLS = 16
ENGINE_CELL, FUEL_CELLS, LINE_CELL, MG1_CELL, MG1_MAP, MG2_CELL, MG2_MAP, SOC_CELL, REGEN_CELL, CRANKING_CELLS, \
    IDLE_CELL = 0, (1, 2), 3, 4, (5, 6), 7, (8, 9), 10, 11, 12, 15
BISECTIONS = 40  # a machine torque cut back to a battery limit: 40 halvings leave 1e-12 of it
REQUEST_SHARE_BISECTIONS = 30  # where the power request crosses its threshold: to 1e-9 of the step
# The longest piece over which the engine's speed ramps (``ramp_share``): with 0.25 s a 1 s step was
# still 1.6 % off a 0.01 s step's fuel on NYCC. A 1 s step takes ten ramp pieces, and two for other cuts.
RAMP_PIECE_S = 0.1
RULES_MAX_PIECES = 12


class Maps(NamedTuple):
    """Tables, SI. Grids are ``components.interpolation.grid`` rows (knots, inverse widths)."""

    engine_speed_rad_s: np.ndarray          # grid of the torque curves
    engine_full_load_nm: np.ndarray
    engine_closed_throttle_nm: np.ndarray
    fuel_speed_rad_s: np.ndarray            # grid of the fuel map
    fuel_torque_nm: np.ndarray              # grid of the fuel map
    fuel_rate_g_s: np.ndarray               # [speed, torque], masked to the torque curve (kinds.masked_fuel_map)
    line_power_w: np.ndarray                # grid of the best-efficiency line
    line_speed_rad_s: np.ndarray
    generator_limit_speed_rad_s: np.ndarray  # grid of MG1's torque curve
    generator_max_torque_nm: np.ndarray
    generator_speed_rad_s: np.ndarray       # grids of MG1's efficiency map
    generator_torque_nm: np.ndarray
    generator_efficiency: np.ndarray
    motor_limit_speed_rad_s: np.ndarray     # grid of MG2's torque curve
    motor_max_torque_nm: np.ndarray
    motor_speed_rad_s: np.ndarray           # grids of MG2's efficiency map
    motor_torque_nm: np.ndarray
    motor_efficiency: np.ndarray
    battery_soc: np.ndarray                 # grid of the three battery curves
    battery_open_circuit_v: np.ndarray
    battery_discharge_resistance_ohm: np.ndarray
    battery_charge_resistance_ohm: np.ndarray
    regen_speed_mps: np.ndarray             # grid of the share of braking regenerated
    regen_share: np.ndarray


# --- the machines and the battery ---------------------------------------------------------------

@compiled
def generator_electrical_w(maps, speed_rad_s: float, torque_nm: float, cells: np.ndarray) -> float:
    """MG1's electrical power, W (> 0 drawn), for a torque it applies to the sun at its speed:
    T·ω/η motoring, T·ω·η generating, η from its map (symmetric in the source: read at |T|)."""
    if torque_nm == 0.0 or speed_rad_s == 0.0:
        return 0.0
    eta, (cells[5], cells[6]) = motor.efficiency(speed_rad_s, abs(torque_nm), maps.generator_speed_rad_s,
                                                 maps.generator_torque_nm, maps.generator_efficiency,
                                                 (cells[5], cells[6]))
    return motor.electrical_power(torque_nm, speed_rad_s, eta)


@compiled
def motor_electrical_w(maps, speed_rad_s: float, torque_nm: float, cells: np.ndarray) -> float:
    """MG2's electrical power, W (> 0 drawn), from its map (the same losses both ways in the source)."""
    if torque_nm == 0.0 or speed_rad_s == 0.0:
        return 0.0
    eta, (cells[8], cells[9]) = motor.efficiency(speed_rad_s, abs(torque_nm), maps.motor_speed_rad_s,
                                                 maps.motor_torque_nm, maps.motor_efficiency, (cells[8], cells[9]))
    return motor.electrical_power(torque_nm, speed_rad_s, eta)


@compiled
def battery_state(p, maps, soc: float, cells: np.ndarray) -> tuple[float, float, float]:
    """(open-circuit voltage V, discharge and charge resistance Ω) at this SOC."""
    return battery.rint_state(maps, soc, cells, SOC_CELL)


@compiled
def soc_edges(p) -> tuple[float, float]:
    """(floor, ceiling) of SOC: the strategy's window within the pack's, [max(soc_min, soc_low),
    min(soc_max, soc_high)]. The rules alone cannot hold the strategy's: a small pack crosses it
    within a step of regeneration or an engine start, so the battery's power is held to it."""
    return max(p[P.SOC_MIN], p[P.SOC_LOW]), min(p[P.SOC_MAX], p[P.SOC_HIGH])


@compiled
def battery_window(p, maps, soc: float, dt_s: float, reserved_a: float,
                   cells: np.ndarray) -> tuple[float, float, float, float, float, float, float]:
    """(largest discharge and charge power at the terminals that the voltage limits allow, the
    same that the SOC window allows within this piece, all W; Voc V; R discharging, charging Ω).
    A discharge current I may take the SOC down to its floor over dt, I ≤ (SOC − floor)·3600·C/dt,
    a charge current up to its ceiling, |I|·η_c ≤ (ceiling − SOC)·3600·C/dt (``soc_edges``); the
    terminal power of a current is Voc·I − R·I². ``reserved_a``: the stored current an engine
    start or stop draws in this piece, which the window's budget carries first."""
    voc, r_dis, r_chg = battery_state(p, maps, soc, cells)
    charge_as = 3600.0 * p[P.BATTERY_CAPACITY_AH] / dt_s
    floor, ceiling = soc_edges(p)
    out_a = max(soc - floor, 0.0) * charge_as - reserved_a
    in_a = max(ceiling - soc, 0.0) * charge_as / p[P.BATTERY_COULOMBIC_EFFICIENCY]
    if out_a >= 0.0:
        window_out = voc * out_a - r_dis * out_a * out_a if out_a < 0.5 * voc / r_dis else np.inf
    else:  # an event drew more than the window held: the rest of the piece must charge it back
        in_now = out_a / p[P.BATTERY_COULOMBIC_EFFICIENCY]
        window_out = voc * in_now - r_chg * in_now * in_now
    return (battery.discharge_power_limit(voc, r_dis, p[P.BATTERY_MIN_VOLTAGE_V]),
            battery.charge_power_limit(voc, r_chg, p[P.BATTERY_MAX_VOLTAGE_V]),
            window_out, voc * in_a + r_chg * in_a * in_a, voc, r_dis, r_chg)


@compiled
def motor_torque_within(maps, torque_nm: float, speed_rad_s: float, other_w: float, discharge_w: float,
                        charge_w: float, cells: np.ndarray) -> float:
    """MG2's torque cut back towards zero until the battery's terminal power (MG2's plus
    ``other_w``) is within [−charge_w, discharge_w]; zero if even that is not."""
    drawn = motor_electrical_w(maps, speed_rad_s, torque_nm, cells) + other_w > discharge_w
    return edge(maps, 0.0, torque_nm, drawn, speed_rad_s, other_w, discharge_w, charge_w, cells)


@compiled
def beyond(w: float, drawn: bool, discharge_w: float, charge_w: float) -> bool:
    """Whether the battery's terminal power ``w`` lies beyond its window's edge on the side
    ``drawn`` names: above ``discharge_w`` if drawn, below −``charge_w`` if not."""
    return w > discharge_w if drawn else w < -charge_w


@compiled
def edge(maps, short_nm: float, past_nm: float, drawn: bool, speed_rad_s: float, other_w: float,
         discharge_w: float, charge_w: float, cells: np.ndarray) -> float:
    """MG2's torque between ``short_nm``, at which the battery's terminal power (MG2's plus
    ``other_w``) is not ``beyond`` the window's edge on the side ``drawn`` names, and
    ``past_nm``, at which it is, nearest the second that is not (bisection: the power is
    monotonic in the torque)."""
    for _ in range(BISECTIONS):
        middle = 0.5 * (short_nm + past_nm)
        if beyond(motor_electrical_w(maps, speed_rad_s, middle, cells) + other_w, drawn, discharge_w, charge_w):
            past_nm = middle
        else:
            short_nm = middle
    return short_nm


@compiled
def motor_torque_beyond(maps, most_nm: float, least_nm: float, speed_rad_s: float, other_w: float,
                        discharge_w: float, charge_w: float, cells: np.ndarray) -> float:
    """MG2's torque nearest zero, on the other side of it, that brings the battery's terminal
    power (MG2's plus ``other_w``, beyond its limits at zero torque) back within [−charge_w,
    discharge_w]: generating, braking the car, if too much is drawn, but never below
    ``least_nm`` (braking more than the driver asks, which a stop could not deliver); motoring,
    the friction brakes taking its push, if too much is given; as far as it may go, ``most_nm``
    or ``least_nm``, if even that does not; just past the window's near edge if that goes beyond its
    far one (a small battery's window can be narrower than MG2's reach)."""
    drawn = other_w > discharge_w
    outer = max(-most_nm, min(least_nm, 0.0)) if drawn else most_nm
    if beyond(motor_electrical_w(maps, speed_rad_s, outer, cells) + other_w, drawn, discharge_w, charge_w):
        return outer
    return edge(maps, outer, 0.0, drawn, speed_rad_s, other_w, discharge_w, charge_w, cells)


# --- evaluate ----------------------------------------------------------------------------------

@compiled
def engine_speed_range(p, ring_rad_s: float) -> tuple[float, float]:
    """(lowest, highest) speed of a running engine, rad/s: its idle and governed speeds, within
    those that keep MG1 within its speed limit, |ω_s| ≤ ω_s,max, at this ring speed (the Willis
    equation: ω_c = (Zs·ω_s + Zr·ω_r)/(Zs + Zr))."""
    zs, zr, most = p[P.SUN_TEETH], p[P.RING_TEETH], p[P.GENERATOR_MAX_SPEED_RAD_S]
    return (max(p[P.ENGINE_IDLE_SPEED_RAD_S], planetary.carrier_speed(-most, ring_rad_s, zs, zr)),
            min(p[P.ENGINE_MAX_SPEED_RAD_S], planetary.carrier_speed(most, ring_rad_s, zs, zr)))


@compiled
def engine_speed_for(p, maps, power_w: float, ring_rad_s: float, before_rad_s: float, dt_s: float,
                     cells: np.ndarray) -> float:
    """The engine's speed for this power: its best-efficiency line, reached from the speed it ran
    at at no more than ``engine_speed_rate_rad_s2`` (a start brings it to its lowest speed),
    within ``engine_speed_range`` at this ring speed."""
    low, high = engine_speed_range(p, ring_rad_s)
    speed, cells[LINE_CELL] = interp1(maps.line_power_w, maps.line_speed_rad_s, power_w, cells[LINE_CELL])
    step = p[P.ENGINE_SPEED_RATE_RAD_S2] * dt_s
    speed = min(max(speed, before_rad_s - step), before_rad_s + step) if before_rad_s > 0.0 else low
    return min(max(speed, low), high)


@compiled
def cranking_efficiency(p, maps, cells: np.ndarray) -> float:
    """MG1's efficiency as it cranks: at its full torque, at the sun speed of an engine at half its
    idle speed with the car standing (read on every evaluation, from cells of its own: with the
    running point's it had sent MG1's next look-up searching)."""
    speed = planetary.sun_speed(0.5 * p[P.ENGINE_IDLE_SPEED_RAD_S], 0.0, p[P.SUN_TEETH], p[P.RING_TEETH])
    return motor.efficiency_at_full_torque(speed, maps.generator_limit_speed_rad_s, maps.generator_max_torque_nm,
                                           maps.generator_speed_rad_s, maps.generator_torque_nm,
                                           maps.generator_efficiency, cells, CRANKING_CELLS)


@compiled
def spinning(p, carrier_rad_s: float, sun_rad_s: float, state, dt_s: float,
             closed_throttle_nm: float) -> tuple[float, float, float, float, float]:
    """Where the kinetic energy of the engine and MG1 comes from and goes, W, over the piece:
    (their change, the part of it the ring carries, what MG1 supplies continuously, what a start
    or stop takes from MG1 as an event, what the engine's friction dissipates).

    With the engine standing at both ends the carrier is held and MG1 turns with the ring
    (ω_s = −(Zr/Zs)·ω_r): the ring carries its inertia. With it running at both ends MG1, which
    sets the engine's speed, supplies or takes the change. A start or a stop is an event: E =
    Δ(½·J_e·ω_c² + ½·J_g·ω_s²), plus at a start the engine's drag |T_ct|·ω_c²/(2·ω̇) over the
    angle it turns spinning up at ``engine_rev_rate_rad_s2``; MG1 supplies E > 0, and E < 0 (a
    flywheel stopping) is dissipated in the engine's friction."""
    before_c, before_s = state[S.ENGINE_SPEED_BEFORE_RAD_S], state[S.GENERATOR_SPEED_BEFORE_RAD_S]
    change_w = (vehicle.kinetic_change_w(p[P.ENGINE_INERTIA_KG_M2], before_c, carrier_rad_s, dt_s)
                + vehicle.kinetic_change_w(p[P.GENERATOR_INERTIA_KG_M2], before_s, sun_rad_s, dt_s))
    was_running, runs = before_c > 0.0, carrier_rad_s > 0.0
    if not was_running and not runs:
        return 0.0, change_w, 0.0, 0.0, 0.0
    if was_running and runs:
        return change_w, 0.0, change_w, 0.0, 0.0
    drag_w = engine.cranking_drag_j(closed_throttle_nm, carrier_rad_s, p[P.ENGINE_REV_RATE_RAD_S2]) / dt_s
    event_w = change_w + drag_w
    return change_w, 0.0, 0.0, max(event_w, 0.0), drag_w + max(-event_w, 0.0)


@compiled
def event_battery(p, electrical_w: float, voc: float, r_discharge: float, dt_s: float) -> tuple[float, float]:
    """(chemical power W, stored current A) of a start's or stop's electrical energy, drawn over
    the time the engine takes to reach idle at its rev rate, t = ω_idle/ω̇ (``battery.event_draw``)."""
    return battery.event_draw(electrical_w, voc, r_discharge, dt_s,
                              engine.run_up_s(p[P.ENGINE_IDLE_SPEED_RAD_S], p[P.ENGINE_REV_RATE_RAD_S2]))


@inlined
def operating_point(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, carrier: float, power_w: float,
                    accessory_w: float, reverse: bool, state, dt_s: float, point: np.ndarray,
                    cells: np.ndarray) -> float:
    """The operating point, written to ``point``, with the engine at speed ``carrier`` rad/s (0:
    stopped) giving ``power_w``, the accessories drawing ``accessory_w``, MG1 holding the
    engine's reaction, MG2 the rest within its curve and the battery's limits. Returns what the
    battery would still carry beyond its limits with MG2 cut back to none, W: > 0 drawn beyond
    them, < 0 given beyond them, 0 within (the point is then the one the battery carries).
    ``reverse``: MG2 may then turn its torque past zero (``motor_torque_beyond``)."""
    clear(point)
    zs, zr = p[P.SUN_TEETH], p[P.RING_TEETH]
    ring = wheel_speed_rad_s * p[P.FINAL_DRIVE_RATIO]
    engine_on = carrier > 0.0
    limit = NO_LIMIT

    # the engine on its line; MG1 holds its reaction torque on the sun
    engine_nm = fuel_g_s = closed = 0.0
    capped = False  # the engine below its power: its torque curve, or MG1's torque on the sun
    if engine_on:
        full_load, closed, cells[ENGINE_CELL] = engine.torque_curves(
            carrier, maps.engine_speed_rad_s, maps.engine_full_load_nm, maps.engine_closed_throttle_nm,
            p[P.ENGINE_MAX_SPEED_RAD_S] * (1.0 + 1e-9), cells[ENGINE_CELL])
        engine_nm = power_w / carrier
        if engine_nm > full_load:
            engine_nm, capped = full_load, True
    sun = planetary.sun_speed(carrier, ring, zs, zr)
    generator_most, cells[MG1_CELL] = motor.torque_limit(sun, maps.generator_limit_speed_rad_s,
                                                         maps.generator_max_torque_nm, cells[MG1_CELL])
    if abs(planetary.sun_reaction_torque(engine_nm, zs, zr)) > generator_most:
        engine_nm, capped = generator_most * (zs + zr) / zs, True
    # a machine beyond its speed limit gives no torque (the engine none through the set either)
    if ring > p[P.MOTOR_MAX_SPEED_RAD_S] * (1.0 + 1e-9):
        limit = MOTOR_SPEED
    elif abs(sun) > p[P.GENERATOR_MAX_SPEED_RAD_S] * (1.0 + 1e-9):
        limit = GENERATOR_SPEED
    overspeed = limit != NO_LIMIT
    if overspeed:
        engine_nm = 0.0
    generator_nm = planetary.sun_reaction_torque(engine_nm, zs, zr)
    if engine_on:
        fuel_g_s, (cells[1], cells[2]) = engine.fuel_rate(carrier, engine_nm, maps.fuel_speed_rad_s,
                                                          maps.fuel_torque_nm, maps.fuel_rate_g_s, (cells[1], cells[2]))

    # the rotating parts' energy; MG1's part of it at its cranking efficiency
    spin_w, ring_spin_w, continuous_w, event_w, friction_w = spinning(p, carrier, sun, state, dt_s, closed)
    eta_crank = cranking_efficiency(p, maps, cells)
    generator_w = generator_electrical_w(maps, sun, generator_nm, cells) + motor.electrical_power(continuous_w, 1.0,
                                                                                                  eta_crank)
    event_elec_w = event_w / eta_crank

    # MG2: what the ring needs beyond the engine's share, within its curve
    share = 1.0
    if wheel_torque_nm < 0.0:
        share, cells[REGEN_CELL] = interp1(maps.regen_speed_mps, maps.regen_share,
                                           wheel_speed_rad_s * p[P.WHEEL_RADIUS_M], cells[REGEN_CELL])
    wheel_nm = wheel_torque_nm * share
    ring_inertia_w = vehicle.kinetic_change_w(p[P.MOTOR_INERTIA_KG_M2], state[S.MOTOR_SPEED_BEFORE_RAD_S], ring,
                                              dt_s) + ring_spin_w
    ring_engine_nm = planetary.ring_share_torque(engine_nm, zs, zr)
    if ring > 0.0:
        ring_w = transmission.lumped_input_power(wheel_nm * wheel_speed_rad_s, p[P.FINAL_DRIVE_EFFICIENCY])
        motor_nm = (ring_w + ring_inertia_w) / ring - ring_engine_nm
    else:
        motor_nm = -ring_engine_nm  # standing: MG2 holds the ring against the engine's share
    motor_most, cells[MG2_CELL] = motor.torque_limit(ring, maps.motor_limit_speed_rad_s, maps.motor_max_torque_nm,
                                                     cells[MG2_CELL])
    if overspeed:
        motor_nm = 0.0
    elif abs(motor_nm) > motor_most:
        motor_nm, limit = min(max(motor_nm, -motor_most), motor_most), MOTOR_TORQUE

    # the battery: its voltage limits and the SOC window's edges, an event's draw carried first
    soc = state[S.SOC]
    event_voc, event_r, _ = battery_state(p, maps, soc, cells)
    event_chemical_w, event_stored_a = event_battery(p, event_elec_w, event_voc, event_r, dt_s)
    voltage_out, voltage_in, window_out, window_in, voc, r_dis, r_chg = battery_window(p, maps, soc, dt_s,
                                                                                       event_stored_a, cells)
    discharge_w, charge_w = min(voltage_out, window_out), min(voltage_in, window_in)
    other_w = generator_w + accessory_w
    terminal_w = motor_electrical_w(maps, ring, motor_nm, cells) + other_w
    if terminal_w > discharge_w or terminal_w < -charge_w:
        motor_nm = motor_torque_within(maps, motor_nm, ring, other_w, discharge_w, charge_w, cells)
        if reverse and ring > 0.0 and not overspeed and not -charge_w <= other_w <= discharge_w:
            asked_w = transmission.lumped_input_power(min(wheel_torque_nm, 0.0) * wheel_speed_rad_s,
                                                      p[P.FINAL_DRIVE_EFFICIENCY])
            motor_nm = motor_torque_beyond(maps, motor_most, (asked_w + ring_inertia_w) / ring - ring_engine_nm, ring,
                                           other_w, discharge_w, charge_w, cells)
        if terminal_w > discharge_w:
            limit = ENGINE_POWER if capped else (SOC_LOW if window_out < voltage_out else BATTERY_POWER)
        else:
            limit = SOC_HIGH if window_in < voltage_in else BATTERY_POWER
    motor_w = motor_electrical_w(maps, ring, motor_nm, cells)
    terminal_w = motor_w + other_w

    if ring > 0.0:  # back through the final drive to the wheels
        drive_w = (motor_nm + ring_engine_nm) * ring - ring_inertia_w
        eff = p[P.FINAL_DRIVE_EFFICIENCY]
        wheel_w = drive_w * eff if drive_w > 0.0 else drive_w / eff
        wheel_nm = wheel_w / wheel_speed_rad_s
    else:
        drive_w = wheel_w = wheel_nm = 0.0
    rotor_stop_w = -ring_inertia_w if ring <= 0.0 else 0.0  # standing: the ring's rotors are braked to rest
    current = battery.current(terminal_w, voc, r_dis if terminal_w > 0.0 else r_chg)
    stored = battery.stored(current, p[P.BATTERY_COULOMBIC_EFFICIENCY]) + event_stored_a
    chemical_w = voc * stored

    if wheel_speed_rad_s <= 0.0:
        mode = STANDSTILL_CHARGE if engine_on else STOPPED
    elif wheel_torque_nm < 0.0:
        mode = HYBRID_BRAKING if engine_on else REGEN
    else:
        mode = HYBRID if engine_on else ELECTRIC
    fuel_w = fuel_g_s * p[P.FUEL_LHV_J_PER_G]
    point[Pt.WHEEL_TORQUE_NM] = wheel_nm
    point[Pt.MODE] = mode
    point[Pt.LIMIT] = limit
    point[Pt.FUEL_RATE_G_S] = fuel_g_s
    point[Pt.FUEL_W] = fuel_w
    point[Pt.BATTERY_TERMINAL_W] = terminal_w + event_elec_w
    point[Pt.BATTERY_CHEMICAL_W] = chemical_w
    point[Pt.ACCESSORY_W] = accessory_w
    point[Pt.ENGINE_SPEED_RAD_S] = carrier
    point[Pt.ENGINE_TORQUE_NM] = engine_nm
    point[Pt.ENGINE_LOSS_W] = fuel_w - engine_nm * carrier + friction_w
    point[Pt.GENERATOR_SPEED_RAD_S] = sun
    point[Pt.GENERATOR_TORQUE_NM] = generator_nm
    point[Pt.GENERATOR_ELECTRICAL_W] = generator_w + event_elec_w
    point[Pt.GENERATOR_LOSS_W] = generator_w + event_elec_w - generator_nm * sun - continuous_w - event_w
    point[Pt.MOTOR_SPEED_RAD_S] = ring
    point[Pt.MOTOR_TORQUE_NM] = motor_nm
    point[Pt.MOTOR_ELECTRICAL_W] = motor_w
    point[Pt.MOTOR_LOSS_W] = motor_w - motor_nm * ring + rotor_stop_w
    point[Pt.BATTERY_CURRENT_A] = current + event_stored_a
    point[Pt.BATTERY_STORED_CURRENT_A] = stored
    point[Pt.BATTERY_VOLTAGE_V] = voc - (r_dis if terminal_w > 0.0 else r_chg) * current
    point[Pt.BATTERY_LOSS_W] = chemical_w - terminal_w - event_elec_w
    point[Pt.REGEN_SHARE] = share
    point[Pt.FINAL_DRIVE_LOSS_W] = drive_w - wheel_w
    point[Pt.RING_INERTIA_W] = ring_inertia_w
    point[Pt.SPIN_INERTIA_W] = spin_w
    point[Pt.CRANKING_W] = continuous_w + event_w
    point[Pt.BATTERY_ACCESSORY_W] = battery.accessory_share_w(accessory_w, terminal_w + event_elec_w)
    return max(terminal_w - discharge_w, 0.0) - max(-charge_w - terminal_w, 0.0)


# evaluate's first operating point is inlined into it; the searches for one the battery carries
# (``eased``, ``within_window``), which try setting after setting, call this compiled twin
operating_point_called = called(operating_point)


@compiled
def engine_power_most(p, maps, speed_rad_s: float, cells: np.ndarray) -> float:
    """The engine's full-load power at this speed, W: T_max(ω)·ω."""
    full_load, _, cells[ENGINE_CELL] = engine.torque_curves(speed_rad_s, maps.engine_speed_rad_s,
                                                            maps.engine_full_load_nm, maps.engine_closed_throttle_nm,
                                                            p[P.ENGINE_MAX_SPEED_RAD_S] * (1.0 + 1e-9),
                                                            cells[ENGINE_CELL])
    return full_load * speed_rad_s


@compiled
def held_speed(p, ring_rad_s: float, before_rad_s: float) -> float:
    """The engine's speed, rad/s, when no change of it is asked: the speed it ran at, within
    ``engine_speed_range`` at this ring speed (MG1's speed limit may move it); 0 if it stood."""
    if before_rad_s <= 0.0:
        return 0.0
    low, high = engine_speed_range(p, ring_rad_s)
    return min(max(before_rad_s, low), high)


@compiled
def eased(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, asked: tuple, eased_to: tuple, whole: bool,
          excess_w: float, state, dt_s: float, point: np.ndarray, cells: np.ndarray) -> tuple[tuple, float]:
    """The setting (engine speed rad/s, engine power W, accessories W) nearest ``asked`` on the
    way x = x₀ + λ·(x₁ − x₀) from ``eased_to`` (x₀) that the battery carries, and its excess
    (``operating_point``): the largest such λ by bisection, the setting at λ = 0 holding and
    ``asked`` breaking the limits by ``excess_w``; ``whole``: λ is 0 or 1 (an engine start or
    stop cannot be done in part). If ``eased_to`` breaks them too, whichever breaks them less.
    ``point`` is left at the setting chosen."""
    low_w = setting_point(p, maps, wheel_speed_rad_s, wheel_torque_nm, eased_to, state, dt_s, point, cells)
    if low_w != 0.0 and abs(low_w) > abs(excess_w):
        return asked, setting_point(p, maps, wheel_speed_rad_s, wheel_torque_nm, asked, state, dt_s, point, cells)
    if low_w != 0.0 or whole:
        return eased_to, low_w
    low, high = 0.0, 1.0
    for _ in range(BISECTIONS):
        middle = 0.5 * (low + high)
        if setting_point(p, maps, wheel_speed_rad_s, wheel_torque_nm, between(eased_to, asked, middle), state, dt_s,
                         point, cells) == 0.0:
            low = middle
        else:
            high = middle
    chosen = between(eased_to, asked, low)
    return chosen, setting_point(p, maps, wheel_speed_rad_s, wheel_torque_nm, chosen, state, dt_s, point, cells)


@compiled
def between(start: tuple, end: tuple, share: float) -> tuple:
    """The setting ``share`` of the way from ``start`` to ``end``, each (engine speed, engine power, accessories)."""
    return (start[0] + share * (end[0] - start[0]), start[1] + share * (end[1] - start[1]),
            start[2] + share * (end[2] - start[2]))


@compiled
def setting_point(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, setting: tuple, state, dt_s: float,
                  point: np.ndarray, cells: np.ndarray) -> float:
    """``operating_point`` at a setting (engine speed rad/s, engine power W, accessories W)."""
    return operating_point_called(p, maps, wheel_speed_rad_s, wheel_torque_nm, setting[0], setting[1], setting[2],
                                  False, state, dt_s, point, cells)


@inlined
def evaluate(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, u: np.ndarray, state, dt_s: float,
             point: np.ndarray, cells: np.ndarray) -> bool:
    """The operating point for the control ``u`` (engine on, engine power kW) that delivers
    ``wheel_torque_nm`` at ``wheel_speed_rad_s`` (braking: its regenerated share), written to
    ``point``: the engine at its power on its line (``engine_speed_for``), MG1 holding its
    reaction, MG2 the rest within its curve and the battery's limits, what is asked eased where
    the battery cannot carry it even with MG2 cut to none (``within_window``); False if a limit
    stops a traction request (``point`` then holds the less it delivers) or a machine would
    overspeed; a braking request held back by MG2's torque or the battery is met, the friction
    brakes taking the rest (``met``)."""
    on = u[U.ENGINE_ON] > 0.5
    power_w = 1000.0 * max(u[U.ENGINE_POWER_KW], 0.0) if on else 0.0
    carrier = engine_speed_for(p, maps, power_w, wheel_speed_rad_s * p[P.FINAL_DRIVE_RATIO],
                               state[S.ENGINE_SPEED_BEFORE_RAD_S], dt_s, cells) if on else 0.0
    asked = (carrier, power_w, p[P.ACCESSORY_ELECTRICAL_W])
    excess_w = operating_point(p, maps, wheel_speed_rad_s, wheel_torque_nm, carrier, power_w,
                               p[P.ACCESSORY_ELECTRICAL_W], False, state, dt_s, point, cells)
    if excess_w == 0.0:
        return met(point, wheel_torque_nm)
    binding = point[Pt.LIMIT]
    within_window(p, maps, wheel_speed_rad_s, wheel_torque_nm, asked, excess_w, state, dt_s, point, cells)
    if point[Pt.LIMIT] == NO_LIMIT:
        point[Pt.LIMIT] = binding
    return wheel_torque_nm < 0.0 and met(point, wheel_torque_nm)  # traction eased to the battery: short


@compiled
def met(point: np.ndarray, wheel_torque_nm: float) -> bool:
    """Whether the point delivers what was asked: no limit binds; or, braking, MG2's torque or the
    battery holds the regeneration back, and the friction brakes take the rest, as in every other
    topology (at the top of the window an optimiser had found no way to brake with the engine
    stopped, and started it). A machine at its speed limit is no operating point at all."""
    limit = point[Pt.LIMIT]
    return limit == NO_LIMIT or (wheel_torque_nm < 0.0 and limit != GENERATOR_SPEED and limit != MOTOR_SPEED
                                 and limit != ENGINE_POWER)


# the strategy's one evaluation of a later start (``start_later_short``) calls this compiled twin,
# so that evaluate is inlined into the strategy once
evaluate_called = called(evaluate)


@compiled
def within_window(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, asked: tuple, excess_w: float, state,
                  dt_s: float, point: np.ndarray, cells: np.ndarray) -> None:
    """The point, into ``point``, nearest the setting ``asked`` (engine speed rad/s, engine
    power W, accessories W) that the battery carries, where ``asked`` breaks its limits by
    ``excess_w`` even with MG2 cut to none: the rotating energy MG1 gives the engine and itself
    as the engine's speed changes, starts or stops, the engine's power through MG1, the
    accessories. Eased in turn (``eased``): the engine's speed change slowed, or its start or
    stop put off (the engine held at the speed it ran at: ``held_speed``); the engine's power
    cut (MG1 generates less of it, or, turning backwards, motors less); with too much drawn,
    the accessories cut, then more engine power (MG1 generating); last, MG2's torque past zero
    (``motor_torque_beyond``). So no SOC integrates past the window (``battery_window``)."""
    carrier, power_w = asked[0], asked[1]
    held = held_speed(p, wheel_speed_rad_s * p[P.FINAL_DRIVE_RATIO], state[S.ENGINE_SPEED_BEFORE_RAD_S])
    if held != carrier:  # what MG1 spins first: the engine's speed change, its start or its stop
        asked, excess_w = eased(p, maps, wheel_speed_rad_s, wheel_torque_nm, asked, (held, power_w, asked[2]),
                                (held > 0.0) != (carrier > 0.0), excess_w, state, dt_s, point, cells)
    if excess_w != 0.0 and asked[0] > 0.0 and asked[1] > 0.0:  # MG1 carries a share of the engine's power
        asked, excess_w = eased(p, maps, wheel_speed_rad_s, wheel_torque_nm, asked, (asked[0], 0.0, asked[2]), False,
                                excess_w, state, dt_s, point, cells)
    if excess_w > 0.0 and asked[2] > 0.0:  # as the IMA and the BEV cut them at their floor
        asked, excess_w = eased(p, maps, wheel_speed_rad_s, wheel_torque_nm, asked, (asked[0], asked[1], 0.0), False,
                                excess_w, state, dt_s, point, cells)
    if excess_w > 0.0 and asked[0] > 0.0:  # MG1 turning forwards generates more of a larger power
        asked, excess_w = eased(p, maps, wheel_speed_rad_s, wheel_torque_nm, asked,
                                (asked[0], engine_power_most(p, maps, asked[0], cells), asked[2]), False, excess_w,
                                state, dt_s, point, cells)
    if excess_w != 0.0:  # the ring's own speed change moves MG1: MG2 takes or gives that against the car
        operating_point_called(p, maps, wheel_speed_rad_s, wheel_torque_nm, asked[0], asked[1], asked[2], True, state,
                               dt_s, point, cells)


# --- strategy ----------------------------------------------------------------------------------

@compiled
def engine_may_switch(p, state, wanted: bool) -> bool:
    """``wanted``, unless the engine switched less than its minimum on or off time ago."""
    return engine.may_switch(wanted, state[S.ENGINE_RUNNING] > 0.5, state[S.TIME_SINCE_SWITCH_S],
                             p[P.ENGINE_MIN_ON_S], p[P.ENGINE_MIN_OFF_S])


@inlined
def start_soc(p, maps, soc: float, ring_rad_s: float, dt_s: float, cells: np.ndarray) -> float:
    """The SOC a start of the engine takes at this ring speed, with the accessories over this
    step and the next: as ``spinning`` prices it, E = ½·J_e·ω_idle² + ½·J_g·(ω_s,1² − ω_s,0²)
    + |T_ct|·ω_idle²/(2·ω̇) (MG1 from −(Zr/Zs)·ω_r to its speed with the engine at idle), through
    MG1 at its cranking efficiency and drawn as ``event_battery`` draws it."""
    zs, zr, idle = p[P.SUN_TEETH], p[P.RING_TEETH], p[P.ENGINE_IDLE_SPEED_RAD_S]
    _, closed, cells[IDLE_CELL] = engine.torque_curves(idle, maps.engine_speed_rad_s, maps.engine_full_load_nm,
                                                       maps.engine_closed_throttle_nm, p[P.ENGINE_MAX_SPEED_RAD_S],
                                                       cells[IDLE_CELL])
    sun_before, sun_after = planetary.sun_speed(0.0, ring_rad_s, zs, zr), planetary.sun_speed(idle, ring_rad_s, zs, zr)
    drag_j = engine.cranking_drag_j(closed, idle, p[P.ENGINE_REV_RATE_RAD_S2])
    energy_j = (0.5 * p[P.ENGINE_INERTIA_KG_M2] * idle * idle + drag_j
                + 0.5 * p[P.GENERATOR_INERTIA_KG_M2] * (sun_after * sun_after - sun_before * sun_before))
    voc, r_discharge, _ = battery_state(p, maps, soc, cells)
    _, stored_a = event_battery(p, max(energy_j, 0.0) / cranking_efficiency(p, maps, cells) / dt_s, voc, r_discharge,
                                dt_s)
    stored_a += battery.current(2.0 * p[P.ACCESSORY_ELECTRICAL_W], voc, r_discharge)
    return stored_a * dt_s / (3600.0 * p[P.BATTERY_CAPACITY_AH])


@compiled
def engine_must_spin(p, ring_rad_s: float) -> bool:
    """With the engine stopped MG1 turns at −(Zr/Zs)·ω_r: beyond its speed limit the engine must run."""
    return p[P.RING_TEETH] / p[P.SUN_TEETH] * ring_rad_s > p[P.GENERATOR_MAX_SPEED_RAD_S]


@compiled
def power_request(p, soc: float, wheel_w: float) -> float:
    """The rules' engine power request, W: P = max(P_w, 0) + P_acc + k·(SOC_target − SOC)."""
    return max(wheel_w, 0.0) + p[P.ACCESSORY_ELECTRICAL_W] + p[P.CHARGE_POWER_PER_SOC_W] * (p[P.SOC_TARGET] - soc)


@compiled
def request_excess(p, soc: float, v: float, v_next: float, accel: float, share: float) -> float:
    """How far the rules' power request exceeds ``engine_off_below_power_w``, W, at ``share`` of
    a step from ``v`` to ``v_next`` at ``accel``, on a level road."""
    speed = v + share * (v_next - v)
    return power_request(p, soc, level_road_force(p, speed, accel) * speed) - p[P.ENGINE_OFF_BELOW_POWER_W]


@inlined
def request_share(p, state, v: float, v_next: float, dt_s: float) -> float:
    """The share of the step at which the rules' power request, the wheels' power at that
    instant, crosses ``engine_off_below_power_w``; NaN if it does not. The road is taken level
    and the SOC moves at the rate of the piece before (the request's SOC term rises as the
    battery drains: judged at the step's start SOC, NYCC's 336th second reached the threshold at
    0.01 s and not at 1 s): the cut only places a piece's end, and each piece's own request then
    decides."""
    soc, soc_change, accel = state[S.SOC], state[S.SOC_RATE_PER_S] * dt_s, (v_next - v) / dt_s
    below_at_start = request_excess(p, soc, v, v_next, accel, 0.0) < 0.0
    if (request_excess(p, soc + soc_change, v, v_next, accel, 1.0) < 0.0) == below_at_start:
        return np.nan
    low, high = 0.0, 1.0
    for _ in range(REQUEST_SHARE_BISECTIONS):
        middle = 0.5 * (low + high)
        if (request_excess(p, soc + middle * soc_change, v, v_next, accel, middle) < 0.0) == below_at_start:
            low = middle
        else:
            high = middle
    return 0.5 * (low + high)


@compiled
def toyota_rules(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, state) -> tuple[bool, bool, float]:
    """A Toyota-like rule set (ADVISOR PTC_PRIUS_JPN's parameters; its rules live in its Simulink
    model): the engine's power request is the wheels' power plus the accessories plus a SOC
    feedback, P = max(T_w·ω_w, 0) + P_acc + k·(SOC_target − SOC). The car drives electrically
    below the electric-launch speed while that request is below ``engine_off_below_power_w``;
    the engine runs above that speed, or when the request is higher, or below
    ``engine_must_run_below_soc``, at least at ``engine_off_below_power_w`` (the surplus charges)
    unless the SOC is above ``soc_high``. Braking, a running engine idles at zero power above
    the electric-launch speed, the highest at which ANL saw the engine off (ADVISOR
    PTC_PRIUS_JPN: "28 mph (45 kph) is max speed with which engine can be off"), and stops
    below it. Returns (wanted, required, power W)."""
    v = wheel_speed_rad_s * p[P.WHEEL_RADIUS_M]
    soc = state[S.SOC]
    request = power_request(p, soc, wheel_torque_nm * wheel_speed_rad_s)
    required = engine_must_spin(p, wheel_speed_rad_s * p[P.FINAL_DRIVE_RATIO]) or soc < p[P.SOC_LOW]
    if wheel_torque_nm <= 0.0 and v > 0.0:
        running = state[S.ENGINE_RUNNING] > 0.5
        return running and v >= p[P.ELECTRIC_LAUNCH_SPEED_MPS], required, \
            max(request, 0.0) if soc < p[P.SOC_LOW] else 0.0
    wanted = (v >= p[P.ELECTRIC_LAUNCH_SPEED_MPS] and wheel_torque_nm > 0.0) \
        or request >= p[P.ENGINE_OFF_BELOW_POWER_W] or soc < p[P.ENGINE_MUST_RUN_BELOW_SOC]
    floor = p[P.ENGINE_OFF_BELOW_POWER_W] if soc < p[P.SOC_HIGH] else 0.0
    return wanted, required, max(request, floor)


@inlined
def start_later_short(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, state, dt_s: float, u: np.ndarray,
                      point: np.ndarray, cells: np.ndarray) -> bool:
    """Whether the engine must run now: with it stopped through this step (``evaluate``), the
    SOC at the step's end, SOC − I_stored·dt/(3600·C), would be within ``start_soc`` of the
    window's floor, from where the battery could no longer start it. Far from the floor, where
    even the most current the pack gives, at its voltage floor (or its matched load), could not
    take it there, the step is not evaluated: the answer is no."""
    floor, capacity_ah = soc_edges(p)[0], p[P.BATTERY_CAPACITY_AH]
    ring_rad_s = wheel_speed_rad_s * p[P.FINAL_DRIVE_RATIO]
    voc, r_discharge, _ = battery_state(p, maps, state[S.SOC], cells)
    most_a = (voc - max(p[P.BATTERY_MIN_VOLTAGE_V], 0.5 * voc)) / r_discharge if r_discharge > 0.0 else np.inf
    lowest = state[S.SOC] - most_a * dt_s / (3600.0 * capacity_ah)
    if lowest > floor + start_soc(p, maps, lowest, ring_rad_s, dt_s, cells):
        return False
    u[U.ENGINE_ON], u[U.ENGINE_POWER_KW] = 0.0, 0.0
    evaluate_called(p, maps, wheel_speed_rad_s, wheel_torque_nm, u, state, dt_s, point, cells)
    soc = state[S.SOC] - point[Pt.BATTERY_STORED_CURRENT_A] * dt_s / (3600.0 * capacity_ah)
    return soc <= floor + start_soc(p, maps, soc, ring_rad_s, dt_s, cells)


@inlined
def strategy(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, state, dt_s: float, u: np.ndarray,
             point: np.ndarray, cells: np.ndarray) -> None:
    """The rules' engine and power, with the minimum on and off times, the engine on whatever
    they say where a later start would find the battery short (``start_later_short``); then,
    where the battery cannot carry what MG2 needs (or take what the engine's share gives it),
    the engine's power moved by the shortfall (or the excess) and tried again, a few times."""
    wanted, required, power_w = toyota_rules(p, maps, wheel_speed_rad_s, wheel_torque_nm, state)
    engine_on = required or engine_may_switch(p, state, wanted)
    if not engine_on:
        engine_on = start_later_short(p, maps, wheel_speed_rad_s, wheel_torque_nm, state, dt_s, u, point, cells)
    u[U.ENGINE_ON], u[U.ENGINE_POWER_KW] = (1.0 if engine_on else 0.0), (1e-3 * power_w if engine_on else 0.0)
    for _ in range(6):
        if evaluate(p, maps, wheel_speed_rad_s, wheel_torque_nm, u, state, dt_s, point, cells):
            return
        limit = int(point[Pt.LIMIT])
        gap_w = (wheel_torque_nm - point[Pt.WHEEL_TORQUE_NM]) * wheel_speed_rad_s
        if (limit in (BATTERY_POWER, SOC_LOW, SOC_HIGH, MOTOR_TORQUE) and wheel_torque_nm > 0.0 and gap_w > 0.0
                and not engine_on):
            # the battery, or MG2's torque (a steep climb from rest, whose power is next to none),
            # cannot drive the car alone: start the engine, however short a time ago it stopped
            engine_on = True
            u[U.ENGINE_ON], u[U.ENGINE_POWER_KW] = 1.0, 1e-3 * max(power_w, gap_w)
        elif limit in (BATTERY_POWER, SOC_LOW, SOC_HIGH) and wheel_torque_nm > 0.0:
            # more engine power for a shortfall, less for an excess the battery cannot take
            u[U.ENGINE_POWER_KW] = max(u[U.ENGINE_POWER_KW] + 1e-3 * (1.15 * gap_w + (200.0 if gap_w > 0.0
                                                                                      else -200.0)), 0.0)
        elif limit == GENERATOR_SPEED and not engine_on:
            engine_on = True
            u[U.ENGINE_ON], u[U.ENGINE_POWER_KW] = 1.0, 0.0
        else:
            return


@compiled
def ramp_share(p, maps, state, v: float, v_next: float, dt_s: float) -> float:
    """A piece of at most ``RAMP_PIECE_S`` where the engine is to move along its line, at the
    step's start or at its end, by more than its speed rate allows in that time (or to start):
    a piece runs at the one speed the rate limit lets the engine reach by its end, so a ramp over
    a whole long step would put the engine at its new speed for all of it. The end counts as
    much as the start: an accelerating car's power request, and the line's speed with it, grows
    with its speed through the step. NaN where the engine holds its speed, or stays stopped."""
    if dt_s <= RAMP_PIECE_S:
        return np.nan
    before, soc, accel = state[S.ENGINE_SPEED_BEFORE_RAD_S], state[S.SOC], (v_next - v) / dt_s
    at_start = power_request(p, soc, level_road_force(p, v, accel) * v)
    at_end = power_request(p, soc, level_road_force(p, v_next, accel) * v_next)
    if (before <= 0.0 and max(at_start, at_end) < p[P.ENGINE_OFF_BELOW_POWER_W]
            and max(v, v_next) < p[P.ELECTRIC_LAUNCH_SPEED_MPS]):
        return np.nan
    most = p[P.ENGINE_SPEED_RATE_RAD_S2] * RAMP_PIECE_S
    for request in (at_start, at_end):
        if abs(interp1(maps.line_power_w, maps.line_speed_rad_s, request, 0)[0] - before) > most:
            return RAMP_PIECE_S / dt_s
    return np.nan


@compiled
def boundary(p, maps, state, v: float, v_next: float, dt_s: float) -> float:
    """The first share of the step at which the electric-launch speed, or the speed above which
    MG1 needs the engine turning, is crossed; NaN if none."""
    spin_mps = (p[P.GENERATOR_MAX_SPEED_RAD_S] * p[P.SUN_TEETH] / p[P.RING_TEETH] / p[P.FINAL_DRIVE_RATIO]
                * p[P.WHEEL_RADIUS_M])
    edge = crank.crossing(v, v_next, p[P.ELECTRIC_LAUNCH_SPEED_MPS], np.nan)
    edge = crank.crossing(v, v_next, spin_mps, edge)
    return crank.speed_share(v, v_next, edge)


@compiled
def rules_boundary(p, maps, state, v: float, v_next: float, dt_s: float) -> float:
    """``boundary``, or where the rules' power request crosses the engine's threshold
    (``request_share``), or where a ramp of the engine's speed ends its piece (``ramp_share``):
    the rules' own choices. (An optimiser prices each step's end on its stage's cost to go, so
    it keeps ``boundary``.)"""
    share = crank.earliest(boundary(p, maps, state, v, v_next, dt_s), request_share(p, state, v, v_next, dt_s))
    share = crank.earliest(share, ramp_share(p, maps, state, v, v_next, dt_s))
    return crank.earliest(share, engine.switch_share(state[S.ENGINE_RUNNING] > 0.5, state[S.TIME_SINCE_SWITCH_S],
                                                     p[P.ENGINE_MIN_ON_S], p[P.ENGINE_MIN_OFF_S], dt_s))


@compiled
def engine_runs(point: np.ndarray) -> bool:
    """Whether the engine turns at the end of this operating point's step."""
    return point[Pt.ENGINE_SPEED_RAD_S] > 0.0


@compiled
def stored_current(p, point: np.ndarray) -> float:
    """The current the cells give (> 0) or store (< 0) over the point's step, an event's draw
    included, A: what ``advance`` integrates into the SOC."""
    return point[Pt.BATTERY_STORED_CURRENT_A]


@compiled
def advance(p, maps, state, point: np.ndarray, dt_s: float) -> None:
    """SOC from the charge the cells gave or stored, and its rate (``request_share``); the
    rotating parts' speeds, for their kinetic energy; whether the engine runs and how long since
    it switched."""
    change = -point[Pt.BATTERY_STORED_CURRENT_A] * dt_s / (3600.0 * p[P.BATTERY_CAPACITY_AH])
    soc = battery.soc_after(state[S.SOC], change, *soc_edges(p))
    state[S.SOC_RATE_PER_S] = (soc - state[S.SOC]) / dt_s
    state[S.SOC] = soc
    state[S.ENGINE_SPEED_BEFORE_RAD_S] = point[Pt.ENGINE_SPEED_RAD_S]
    state[S.GENERATOR_SPEED_BEFORE_RAD_S] = point[Pt.GENERATOR_SPEED_RAD_S]
    state[S.MOTOR_SPEED_BEFORE_RAD_S] = point[Pt.MOTOR_SPEED_RAD_S]
    running = 1.0 if engine_runs(point) else 0.0
    state[S.TIME_SINCE_SWITCH_S] = engine.time_in_state(state[S.TIME_SINCE_SWITCH_S], state[S.ENGINE_RUNNING] > 0.5,
                                                        running > 0.5, dt_s)
    state[S.ENGINE_RUNNING] = running


def initial_state(parameters: np.ndarray, speed_mps: float) -> np.ndarray:
    """The battery at its initial SOC; the engine stopped, long enough to start at once, or, below
    the SOC at which it must run, running at its idle speed (a start cranked from a battery at the
    floor of its window could take it below); MG2 turning with the car at the cycle's first speed
    and MG1 as the Willis equation makes it."""
    p = parameters
    ring = speed_mps / p[P.WHEEL_RADIUS_M] * p[P.FINAL_DRIVE_RATIO]
    running = p[P.SOC_INITIAL] < p[P.ENGINE_MUST_RUN_BELOW_SOC]
    carrier = p[P.ENGINE_IDLE_SPEED_RAD_S] if running else 0.0
    sun = planetary.sun_speed(carrier, ring, p[P.SUN_TEETH], p[P.RING_TEETH])
    return np.array([p[P.SOC_INITIAL], carrier, sun, ring, float(running), 1e9, 0.0])


def recharge_efficiency(parameters: np.ndarray) -> float:
    """Not charged from the grid: no wall energy (NaN)."""
    return float("nan")


# --- the controls an optimiser chooses among (``optimal/``) ------------------------------------

@compiled
def candidate_count(p, maps, splits: int) -> int:
    """``splits`` engine powers, and the engine off."""
    return splits + 1


@compiled
def candidate(p, maps, wheel_speed_rad_s: float, gear: int, c: int, splits: int, u: np.ndarray,
              cells: np.ndarray) -> None:
    """The ``c``-th control into ``u``: the engine on at an even share of its best-efficiency
    line's powers, from its lowest (none: turning, as MG1's speed limit may need it) to its
    highest; the last one the engine off. No gear: ``gear`` is ignored."""
    if c >= splits:
        u[U.ENGINE_ON], u[U.ENGINE_POWER_KW] = 0.0, 0.0
        return
    lowest, highest = maps.line_power_w[0, 0], maps.line_power_w[0, -1]
    u[U.ENGINE_ON], u[U.ENGINE_POWER_KW] = 1.0, 1e-3 * (lowest + (highest - lowest) * c / max(splits - 1, 1))


@compiled
def stage_state(p, maps, wheel_start_rad_s: float, previous_gear: int, running: bool, u: np.ndarray,
                state: np.ndarray) -> None:
    """The state a step starts from, for an optimiser that tracks only SOC and whether the
    engine runs: the engine stopped (a start of it is then priced, as in the forward loop) or
    turning where the candidate ``u`` puts it on its best-efficiency line, so that its speed and
    its rotating energy change only as far as the ring's speed moves MG1 (``state_at_speed``).
    ECMS's standstill break-even weighs a candidate run steadily so; the DP tracks the engine's
    speed itself (``tracked_stage_state``)."""
    ring = wheel_start_rad_s * p[P.FINAL_DRIVE_RATIO]
    line, _ = interp1(maps.line_power_w, maps.line_speed_rad_s, 1000.0 * u[U.ENGINE_POWER_KW], 0)
    state_at_speed(p, ring, line if running else 0.0, state)


@compiled
def state_at_speed(p, ring_rad_s: float, carrier_rad_s: float, state: np.ndarray) -> None:
    """The state a DP's step starts from, the engine at ``carrier_rad_s`` (0: stopped) within
    ``engine_speed_range`` at this ring speed: MG2 and the ring at the wheels' speed at the
    step's start, MG1 where the Willis equation puts it; SOC at the run's initial one, still (the DP
    works out the battery at every SOC itself), the last switch long enough ago that the
    minimum on and off times never bind."""
    carrier = 0.0
    if carrier_rad_s > 0.0:
        low, high = engine_speed_range(p, ring_rad_s)
        carrier = min(max(carrier_rad_s, low), high)
    state[S.SOC] = p[P.SOC_INITIAL]
    state[S.ENGINE_SPEED_BEFORE_RAD_S] = carrier
    state[S.GENERATOR_SPEED_BEFORE_RAD_S] = planetary.sun_speed(carrier, ring_rad_s, p[P.SUN_TEETH], p[P.RING_TEETH])
    state[S.MOTOR_SPEED_BEFORE_RAD_S] = ring_rad_s
    state[S.ENGINE_RUNNING] = 1.0 if carrier > 0.0 else 0.0
    state[S.TIME_SINCE_SWITCH_S] = np.inf
    state[S.SOC_RATE_PER_S] = 0.0


# --- the engine's speed as the DP's state ------------------------------------------------------
# The forward model carries the engine's speed from step to step: a running engine moves along
# its line at no more than ``engine_speed_rate_rad_s2``, MG1 supplying and taking back the
# change of the engine's and its own ½·J·ω² at its cranking efficiency either way, and a stop
# loses what the flywheel holds. A DP that knew only whether the engine runs started each step
# with the engine already at its candidate's speed, and so priced none of that: its replay on
# the power split had burnt 6.0 % more than it planned on NYCC, 1.7 % on UDDS, the rotating
# energy's round trips a third of it and the replay's choices, costed where the engine really
# turned, the rest. The DP's engine state is therefore the engine's speed, stopped or at the
# line's speed of one of the candidates' powers: a step that ends off those speeds (held by the
# rate limit or by MG1's speed limit) ends in the state of the nearest.

@compiled
def engine_states(p, maps, splits: int) -> int:
    """The DP's engine states: stopped (0), and turning at each distinct speed the running
    candidates' powers put the engine at on its line (``speed_node``; the lowest powers, all at
    its idle speed, make one state, not one each)."""
    return 1 + line_speeds(maps, splits, 0, np.nan)[0]


@compiled
def line_speeds(maps, splits: int, e: int, carrier_rad_s: float) -> tuple[int, float, int]:
    """Of the distinct speeds, rad/s, at which the running candidates' powers (``candidate``)
    put the engine on its best-efficiency line, in the candidates' order: (how many; the
    ``e``-th, from 1, 0 for none; the first nearest ``carrier_rad_s``, from 1)."""
    lowest, highest = maps.line_power_w[0, 0], maps.line_power_w[0, -1]
    count, chosen, previous, nearest, gap = 0, 0.0, -np.inf, 1, np.inf
    for c in range(splits):
        speed = interp1(maps.line_power_w, maps.line_speed_rad_s,
                        lowest + (highest - lowest) * c / max(splits - 1, 1), 0)[0]
        if speed != previous:
            count, previous = count + 1, speed
            if count == e:
                chosen = speed
            if abs(speed - carrier_rad_s) < gap:
                nearest, gap = count, abs(speed - carrier_rad_s)
    return count, chosen, nearest


@compiled
def speed_node(p, maps, e: int, splits: int) -> float:
    """Engine state ``e``'s speed, rad/s: 0 stopped, else the ``e``-th distinct speed of the
    running candidates on the line (``line_speeds``)."""
    return line_speeds(maps, splits, e, np.nan)[1] if e > 0 else 0.0


@compiled
def tracked_stage_state(p, maps, wheel_start_rad_s: float, previous_gear: int, e: int, splits: int, u: np.ndarray,
                        state: np.ndarray) -> None:
    """The state a DP's step starts from in engine state ``e``: the engine at its speed
    (``speed_node``), within its range at the ring's speed (``state_at_speed``)."""
    state_at_speed(p, wheel_start_rad_s * p[P.FINAL_DRIVE_RATIO], speed_node(p, maps, e, splits), state)


@compiled
def engine_state(p, maps, point: np.ndarray, splits: int) -> int:
    """The engine state a point's step ends in: 0 if the engine stands, else the one whose speed
    is nearest the engine's (the first of equal ones)."""
    carrier = point[Pt.ENGINE_SPEED_RAD_S]
    return line_speeds(maps, splits, 0, carrier)[2] if carrier > 0.0 else 0


@compiled
def stored_w(p, state, point: np.ndarray) -> float:
    """The power, W, the step puts into the engine's and MG1's rotation when the engine ran at
    its start: ECMS, which does not track the engine's speed, counts it as kept in the battery,
    for it comes back as the engine slows (and what a stop leaves in it is lost, which the price
    then sees). A start's is the optimiser's own cost; with the engine standing MG1 turns with
    the ring, a part of the car's motion."""
    return point[Pt.SPIN_INERTIA_W] if state[S.ENGINE_RUNNING] > 0.5 else 0.0


# Does a fuel figure need its battery brought back to where it began (SOC correction)?
CHARGE_SUSTAINING = True
STRATEGIES = {"toyota_rules": compile_strategy(DECLARATION, strategy, rules_boundary, advance, RULES_MAX_PIECES)}
