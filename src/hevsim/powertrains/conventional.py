"""A conventional car: engine → launch clutch → gearbox and final drive → wheels. The engine
drives the accessories; there is no traction battery.

Two descriptions of the drivetrain share this evaluator:

* ``manual``: the engine on its measured fuel map (speed × torque), a manual gearbox with a
  loss map, and a dry clutch that slips at launch with the engine at its launch speed (the
  gear is the control);
* ``lumped`` (NREL FASTSim's conventional model): the engine's efficiency as a function of its
  output power only and one constant drivetrain efficiency; engine speed is not modelled, and
  with no engine drag all braking is by the friction brakes.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..components import engine, transmission
from ..jit import compiled
from .declaration import Declaration
from .loop import compile_loop, compile_variants, crossing

DECLARATION = Declaration(
    kind="conventional",
    parameters=("engine_idle_speed_rad_s", "engine_launch_speed_rad_s", "engine_max_speed_rad_s",
                "engine_inertia_kg_m2", "engine_rev_rate_rad_s2", "fuel_lhv_j_per_g", "engine_max_power_w",
                "lumped", "drivetrain_efficiency", "final_drive_scale", "min_time_in_gear_s", "accessory_mechanical_w"),
    point=("gear", "engine_speed_rad_s", "engine_torque_nm", "gearbox_input_torque_nm", "engine_loss_w",
           "gearbox_loss_w", "clutch_loss_w", "engine_inertia_w", "engine_speed_end_rad_s", "wheel_speed_end_rad_s"),
    # engine and wheel speeds at the end of the last step; the gear engaged, from 1 (0: clutch not
    # engaged), and for how long
    state=("engine_speed_before_rad_s", "wheel_speed_before_rad_s", "engaged_gear", "time_in_gear_s"),
    modes=("idle", "launch", "drive", "fuel_cut"),
    limits=("none", "engine_torque", "engine_power", "engine_speed"),
    controls=("gear",),  # 1-based, as in the trace
    engine_on_modes=("idle", "launch", "drive", "fuel_cut"),  # no stop-start: the engine runs throughout
)
P, Pt, S, U = DECLARATION.P, DECLARATION.Pt, DECLARATION.S, DECLARATION.U
IDLE, LAUNCH, DRIVE, FUEL_CUT = range(4)
NO_LIMIT, ENGINE_TORQUE, ENGINE_POWER, ENGINE_SPEED = range(4)
# Warm-start cells of the look-ups (``cells``): curves, fuel map (2), power curve, gearbox map (2).
CELLS = 6
GEARBOX_ITERATIONS = 4  # T_w = N·T_in − T_loss(T_w): the loss map's slope is far below 1, a few suffice


class Maps(NamedTuple):
    """Tables, SI. Grids are ``components.interpolation.grid`` rows (knots, inverse widths)."""

    engine_speed_rad_s: np.ndarray       # grid of the two torque curves
    engine_full_load_nm: np.ndarray
    engine_closed_throttle_nm: np.ndarray
    fuel_speed_rad_s: np.ndarray         # grid
    fuel_torque_nm: np.ndarray           # grid
    fuel_rate_g_s: np.ndarray            # [speed, torque]
    power_fraction: np.ndarray           # grid of the lumped engine's efficiency curve
    power_efficiency: np.ndarray
    overall_ratios: np.ndarray           # gear × final drive
    upshift_speeds_mps: np.ndarray       # len(overall_ratios) − 1
    gearbox_speed_rad_s: np.ndarray      # grid, wheel side
    gearbox_torque_nm: np.ndarray        # grid, wheel side
    gearbox_loss_nm: np.ndarray          # [gear, speed, torque], wheel side


@compiled
def clear(point: np.ndarray) -> None:
    for i in range(point.shape[0]):
        point[i] = 0.0


@compiled
def evaluate(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, u: np.ndarray, state, dt_s: float,
             point: np.ndarray, cells: np.ndarray) -> bool:
    """The operating point that delivers ``wheel_torque_nm`` at ``wheel_speed_rad_s`` in gear
    ``u[U.GEAR]`` (from 1), written to ``point``; False if the engine cannot deliver that torque
    (``point`` then holds the most it can). Braking harder than the engine drags is left to
    the friction brakes: the wheel torque delivered is then above the one asked."""
    clear(point)
    if p[P.LUMPED] > 0.0:
        return lumped(p, maps, wheel_speed_rad_s, wheel_torque_nm, point, cells)
    return geared(p, maps, wheel_speed_rad_s, wheel_torque_nm, int(u[U.GEAR]) - 1, state, dt_s, point, cells)


@compiled
def lumped(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, point: np.ndarray, cells: np.ndarray) -> bool:
    """FASTSim's conventional car: P_engine = P_wheels/η_drivetrain + P_accessories ≤ P_max."""
    wheel_w = max(wheel_torque_nm * wheel_speed_rad_s, 0.0)  # no engine braking in this model
    input_w = transmission.lumped_input_power(wheel_w, p[P.DRIVETRAIN_EFFICIENCY])
    accessory = p[P.ACCESSORY_MECHANICAL_W]
    feasible = input_w + accessory <= p[P.ENGINE_MAX_POWER_W]
    if not feasible:
        input_w = max(p[P.ENGINE_MAX_POWER_W] - accessory, 0.0)
        wheel_w = input_w * p[P.DRIVETRAIN_EFFICIENCY]
        point[Pt.LIMIT] = ENGINE_POWER
    shaft_w = input_w + accessory
    fuel_g_s, cells[3] = engine.fuel_rate_of_power(shaft_w, p[P.ENGINE_MAX_POWER_W], maps.power_fraction,
                                                   maps.power_efficiency, p[P.FUEL_LHV_J_PER_G], cells[3])
    fuel_w = fuel_g_s * p[P.FUEL_LHV_J_PER_G]
    delivered_nm = wheel_w / wheel_speed_rad_s if wheel_speed_rad_s > 0.0 else 0.0
    point[Pt.WHEEL_TORQUE_NM] = min(delivered_nm, wheel_torque_nm) if wheel_torque_nm >= 0.0 else 0.0
    point[Pt.MODE] = DRIVE if input_w > 0.0 else IDLE
    point[Pt.FUEL_RATE_G_S] = fuel_g_s
    point[Pt.FUEL_W] = fuel_w
    point[Pt.ACCESSORY_W] = accessory
    point[Pt.ENGINE_SPEED_RAD_S] = math.nan  # not modelled
    point[Pt.ENGINE_TORQUE_NM] = math.nan
    point[Pt.GEARBOX_INPUT_TORQUE_NM] = math.nan
    point[Pt.ENGINE_LOSS_W] = fuel_w - shaft_w
    point[Pt.GEARBOX_LOSS_W] = input_w - point[Pt.WHEEL_TORQUE_NM] * wheel_speed_rad_s
    return feasible


@compiled
def output_torque(input_nm: float, ratio: float, gear: int, wheel_speed_rad_s: float, first_guess_nm: float,
                  maps, cells: np.ndarray) -> float:
    """Wheel torque, N·m, for a gearbox input torque: the root of T_w = N·T_in − T_loss(ω_w, T_w),
    the loss read where the map is tabulated, at the output."""
    out = first_guess_nm
    for _ in range(GEARBOX_ITERATIONS):
        loss, (cells[4], cells[5]) = transmission.loss_torque(gear, wheel_speed_rad_s, out, maps.gearbox_speed_rad_s,
                                                              maps.gearbox_torque_nm, maps.gearbox_loss_nm,
                                                              (cells[4], cells[5]))
        out = transmission.wheel_torque(input_nm, ratio, loss, wheel_speed_rad_s)
    return out


@compiled
def geared(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, gear: int, state, dt_s: float,
           point: np.ndarray, cells: np.ndarray) -> bool:
    """Engine on its fuel map, a dry launch clutch, a manual gearbox with its loss map."""
    ratio = maps.overall_ratios[gear] * p[P.FINAL_DRIVE_SCALE]
    input_speed = wheel_speed_rad_s * ratio
    loss = 0.0
    if wheel_speed_rad_s > 0.0:
        loss, (cells[4], cells[5]) = transmission.loss_torque(gear, wheel_speed_rad_s, wheel_torque_nm,
                                                              maps.gearbox_speed_rad_s, maps.gearbox_torque_nm,
                                                              maps.gearbox_loss_nm, (cells[4], cells[5]))
    input_nm = transmission.input_torque(wheel_torque_nm, ratio, loss)
    idle, launch = p[P.ENGINE_IDLE_SPEED_RAD_S], p[P.ENGINE_LAUNCH_SPEED_RAD_S]

    # The clutch: slipping to launch, engaged above idle, otherwise open with the engine idling.
    # Speeds at the step's start and end as well as its middle: the engine's kinetic energy
    # changes between the two ends.
    wheel_start = state[S.WHEEL_SPEED_BEFORE_RAD_S]
    wheel_end = 2.0 * wheel_speed_rad_s - wheel_start
    input_start = wheel_start * ratio
    previous = state[S.ENGINE_SPEED_BEFORE_RAD_S]
    start, sync_loss_w, blip_w = previous, 0.0, 0.0
    if wheel_torque_nm > 0.0 and input_speed < launch:
        mode = LAUNCH
        end = approach(max(previous, idle), launch, p[P.ENGINE_REV_RATE_RAD_S2] * dt_s)
        if 0.5 * (previous + end) < input_speed:
            mode, input_nm = IDLE, 0.0  # still revving up below the gearbox's speed: the clutch cannot drive yet
    elif input_speed >= idle and wheel_speed_rad_s > 0.0:
        mode = DRIVE
        start, sync_loss_w, blip_w = synchronise(p, previous, input_start, dt_s)
        end = wheel_end * ratio
    else:
        mode = IDLE
        end = run_down(p, maps, previous, dt_s, cells)
        input_nm = 0.0
    engine_speed = 0.5 * (start + end)
    running_down = mode == IDLE and end > idle
    # The crank also carries the accessories and the change of the engine's own kinetic energy.
    inertia_w = 0.5 * p[P.ENGINE_INERTIA_KG_M2] * (end * end - start * start) / dt_s
    crank_load_nm = (p[P.ACCESSORY_MECHANICAL_W] + inertia_w) / engine_speed
    engine_nm = input_nm + crank_load_nm

    full_load, closed, cells[0] = engine.torque_curves(engine_speed, maps.engine_speed_rad_s,
                                                       maps.engine_full_load_nm, maps.engine_closed_throttle_nm,
                                                       p[P.ENGINE_MAX_SPEED_RAD_S], cells[0])
    feasible = True
    limit = NO_LIMIT
    fuel_cut = False
    if engine_nm > full_load and mode != IDLE:  # idling, the engine carries only its own small load
        feasible = False
        limit = ENGINE_SPEED if engine_speed >= p[P.ENGINE_MAX_SPEED_RAD_S] else ENGINE_TORQUE
        engine_nm = full_load
    elif engine_nm <= closed and mode == DRIVE:
        engine_nm = closed  # braking harder than the engine drags: fuel cut, friction brakes do the rest
        fuel_cut = True
        mode = FUEL_CUT
    elif engine_nm <= closed or running_down:
        fuel_cut = True  # declutched above idle: the flywheel's energy goes into the engine's friction
    if mode == IDLE:
        wheel_torque_nm, loss = 0.0, 0.0
    elif engine_nm != input_nm + crank_load_nm:
        input_nm = engine_nm - crank_load_nm
        if mode == LAUNCH:
            input_nm = max(input_nm, 0.0)  # a slipping clutch carries torque from the engine only
            engine_nm = input_nm + crank_load_nm
        wheel_torque_nm = output_torque(input_nm, ratio, gear, wheel_speed_rad_s, wheel_torque_nm, maps, cells)
        loss = transmission.wheel_torque(input_nm, ratio, 0.0, wheel_speed_rad_s) - wheel_torque_nm

    fuel_g_s = 0.0
    if not fuel_cut:
        fuel_g_s, (cells[1], cells[2]) = engine.fuel_rate(engine_speed, engine_nm, maps.fuel_speed_rad_s,
                                                          maps.fuel_torque_nm, maps.fuel_rate_g_s,
                                                          (cells[1], cells[2]))
    if blip_w > 0.0:
        fuel_g_s += blip_fuel_rate(p, maps, engine_speed, blip_w, cells)
    fuel_w = fuel_g_s * p[P.FUEL_LHV_J_PER_G]
    point[Pt.WHEEL_TORQUE_NM] = wheel_torque_nm
    point[Pt.MODE] = mode
    point[Pt.LIMIT] = limit
    point[Pt.FUEL_RATE_G_S] = fuel_g_s
    point[Pt.FUEL_W] = fuel_w
    point[Pt.ACCESSORY_W] = p[P.ACCESSORY_MECHANICAL_W]
    point[Pt.GEAR] = gear + 1
    point[Pt.ENGINE_SPEED_RAD_S] = engine_speed
    point[Pt.ENGINE_TORQUE_NM] = engine_nm
    point[Pt.GEARBOX_INPUT_TORQUE_NM] = input_nm
    point[Pt.ENGINE_LOSS_W] = fuel_w - engine_nm * engine_speed - blip_w
    point[Pt.GEARBOX_LOSS_W] = loss * wheel_speed_rad_s
    slip_w = transmission.clutch_slip_loss_w(input_nm, engine_speed, input_speed) if mode == LAUNCH else 0.0
    point[Pt.CLUTCH_LOSS_W] = slip_w + sync_loss_w
    point[Pt.ENGINE_INERTIA_W] = 0.5 * p[P.ENGINE_INERTIA_KG_M2] * (end * end - previous * previous) / dt_s
    point[Pt.ENGINE_SPEED_END_RAD_S] = end
    point[Pt.WHEEL_SPEED_END_RAD_S] = wheel_end
    return feasible


@compiled
def approach(speed: float, target: float, most: float) -> float:
    """``speed`` moved towards ``target`` by at most ``most``."""
    return min(speed + most, target) if speed < target else max(speed - most, target)


@compiled
def run_down(p, maps, previous: float, dt_s: float, cells: np.ndarray) -> float:
    """Engine speed, rad/s, at the end of a step declutched: above idle it coasts down with the
    fuel cut at the rate its drag and the accessories slow it, J·dω/dt = T_ct(ω) − P_acc/ω, to
    idle. (Dropping to idle at once would burn no fuel for one step, however short the step.)"""
    idle, inertia = p[P.ENGINE_IDLE_SPEED_RAD_S], p[P.ENGINE_INERTIA_KG_M2]
    if previous <= idle or inertia <= 0.0:
        return idle
    closed = engine.torque_curves(previous, maps.engine_speed_rad_s, maps.engine_full_load_nm,
                                  maps.engine_closed_throttle_nm, p[P.ENGINE_MAX_SPEED_RAD_S], cells[0])[1]
    deceleration = (p[P.ACCESSORY_MECHANICAL_W] / previous - closed) / inertia
    return max(idle, previous - deceleration * dt_s)


@compiled
def synchronise(p, previous: float, input_start: float, dt_s: float) -> tuple[float, float, float]:
    """The clutch closing on a gearbox input turning at another speed than the engine (a gear
    change, or engaging after coasting declutched): the engine's speed jumps from ω₀ to the
    input's ω₁. Returns (ω₁, rad/s; the clutch's heat, W; the engine's rev-match power, W),
    each the step's share of the event.

    Engine faster, the flywheel's ½·J·(ω₀² − ω₁²) goes into the clutch as it closes. Engine
    slower, the driver blips the throttle with the clutch open to bring it up to ω₁
    (``blip_fuel_rate`` prices that). Neither pushes on the car, so neither depends on how long
    the step is.
    """
    stored_w = 0.5 * p[P.ENGINE_INERTIA_KG_M2] * (input_start * input_start - previous * previous) / dt_s
    if stored_w <= 0.0:
        return input_start, -stored_w, 0.0
    return input_start, 0.0, stored_w


@compiled
def blip_fuel_rate(p, maps, speed_rad_s: float, blip_w: float, cells: np.ndarray) -> float:
    """Fuel rate, g/s, of a rev-match blip of ``blip_w``: its energy at the brake efficiency of
    the engine at full load at the speed it revs to (at most its governed speed), a point of
    its map, so no blip makes the engine better than its map; the fuel of the blip does not
    depend on the step either."""
    speed = min(speed_rad_s, p[P.ENGINE_MAX_SPEED_RAD_S])
    full_load = engine.torque_curves(speed, maps.engine_speed_rad_s, maps.engine_full_load_nm,
                                     maps.engine_closed_throttle_nm, np.inf, cells[0])[0]
    full_fuel = engine.fuel_rate(speed, full_load, maps.fuel_speed_rad_s, maps.fuel_torque_nm, maps.fuel_rate_g_s,
                                 (cells[1], cells[2]))[0]
    return blip_w * full_fuel / (full_load * speed)


@compiled
def held_or_scheduled(p, maps, speed_mps: float, braking: bool, state) -> int:
    """The scheduled gear for this speed, or, braking, the gear engaged if that is higher."""
    gear = transmission.gear_for_speed(speed_mps, maps.upshift_speeds_mps)
    engaged = int(state[S.ENGAGED_GEAR]) - 1
    return max(gear, engaged) if braking else gear


@compiled
def shift_schedule(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, state, dt_s: float, u: np.ndarray,
                   point: np.ndarray, cells: np.ndarray) -> None:
    """The gear of the speed schedule (gear k+1 from upshift_speeds[k]), except that a driver
    braking does not shift down: the gear is held until the clutch opens at idle. If the engine
    cannot deliver the torque asked, the driver kicks down to the highest lower gear that can,
    or else to the one that gives the most. A gear, once engaged, is kept for at least
    ``min_time_in_gear_s`` (a driver does not shift twice in a second: without it, a car at
    the edge of a gear's reach would hunt between two gears at every step). Leaves the gear in
    ``u`` and its operating point in ``point``."""
    gear = held_or_scheduled(p, maps, wheel_speed_rad_s * p[P.WHEEL_RADIUS_M], wheel_torque_nm < 0.0, state)
    engaged = int(state[S.ENGAGED_GEAR]) - 1
    settled = engaged < 0 or state[S.TIME_IN_GEAR_S] >= p[P.MIN_TIME_IN_GEAR_S] - 1e-9
    if not settled:
        over_revving = wheel_speed_rad_s * maps.overall_ratios[engaged] * p[P.FINAL_DRIVE_SCALE] \
            >= p[P.ENGINE_MAX_SPEED_RAD_S]
        if not over_revving:
            gear = engaged
    u[U.GEAR] = gear + 1
    if evaluate(p, maps, wheel_speed_rad_s, wheel_torque_nm, u, state, dt_s, point, cells) or gear == 0 \
            or not settled:
        return
    best, most = gear, point[Pt.WHEEL_TORQUE_NM]
    for lower in range(gear - 1, -1, -1):
        u[U.GEAR] = lower + 1
        if evaluate(p, maps, wheel_speed_rad_s, wheel_torque_nm, u, state, dt_s, point, cells):
            return
        if point[Pt.WHEEL_TORQUE_NM] > most:
            best, most = lower, point[Pt.WHEEL_TORQUE_NM]
    u[U.GEAR] = best + 1
    evaluate(p, maps, wheel_speed_rad_s, wheel_torque_nm, u, state, dt_s, point, cells)


@compiled
def shift_boundary(p, maps, state, v: float, v_next: float) -> float:
    """The first speed between ``v`` and ``v_next`` where the schedule changes gear or the
    clutch changes state (the input shaft at the engine's idle or launch speed), NaN if none."""
    if p[P.LUMPED] > 0.0:
        return np.nan
    edge = np.nan
    for k in range(maps.upshift_speeds_mps.shape[0]):
        edge = crossing(v, v_next, maps.upshift_speeds_mps[k], edge)
    r = p[P.WHEEL_RADIUS_M]
    engaged = int(state[S.ENGAGED_GEAR]) - 1
    for speed in (v, v_next):
        for gear in (transmission.gear_for_speed(speed, maps.upshift_speeds_mps), engaged):
            if gear >= 0:
                ratio = maps.overall_ratios[gear] * p[P.FINAL_DRIVE_SCALE]
                edge = crossing(v, v_next, p[P.ENGINE_IDLE_SPEED_RAD_S] * r / ratio, edge)
                edge = crossing(v, v_next, p[P.ENGINE_LAUNCH_SPEED_RAD_S] * r / ratio, edge)
    return edge


@compiled
def advance(p, maps, state, point: np.ndarray, dt_s: float) -> None:
    """The engine's speed (its kinetic energy carries over to the next step) and the gear it is
    engaged in (a change of gear is a clutch event, ``synchronise``)."""
    if p[P.LUMPED] <= 0.0:
        state[S.ENGINE_SPEED_BEFORE_RAD_S] = point[Pt.ENGINE_SPEED_END_RAD_S]
        state[S.WHEEL_SPEED_BEFORE_RAD_S] = point[Pt.WHEEL_SPEED_END_RAD_S]
        engaged = point[Pt.MODE] == DRIVE or point[Pt.MODE] == FUEL_CUT
        gear = point[Pt.GEAR] if engaged else 0.0
        state[S.TIME_IN_GEAR_S] = state[S.TIME_IN_GEAR_S] + dt_s if gear == state[S.ENGAGED_GEAR] else 0.0
        state[S.ENGAGED_GEAR] = gear


def initial_state(parameters: np.ndarray, speed_mps: float) -> np.ndarray:
    """The engine idling (the run starts with it warm and turning), declutched, the car at the
    cycle's first speed."""
    idle = 0.0 if parameters[P.LUMPED] > 0.0 else parameters[P.ENGINE_IDLE_SPEED_RAD_S]
    return np.array([idle, speed_mps / parameters[P.WHEEL_RADIUS_M], 0.0, 0.0])


STRATEGIES = {"shift_schedule": shift_schedule}
run = compile_loop(DECLARATION, shift_schedule, shift_boundary, advance, record=False)
run_traced = compile_loop(DECLARATION, shift_schedule, shift_boundary, advance, record=True)
run_variants = compile_variants(run)


def recharge_efficiency(parameters: np.ndarray) -> float:
    """Not charged from the grid: no wall energy (NaN)."""
    return float("nan")
