"""The crank drivetrain shared by the topologies with an engine on a manual gearbox: engine (and,
on a parallel hybrid, an electric machine on the same crankshaft) → dry launch clutch → gearbox
and final drive → wheels.

A topology that uses it opens its declaration with ``CRANK_PARAMETERS``, ``CRANK_POINT``,
``CRANK_STATE``, ``CRANK_MODES`` and ``CRANK_LIMITS`` (``extends_crank`` checks), and its Maps
with the fields of ``CrankMaps``: the functions here read those slots and fields by name, so
each compiles for every such topology.

One step of the crank is two calls: ``motion`` settles the clutch and the crank's speeds (at
the step's start, middle and end), ``operating_point`` the torques at the middle speed given
the machine's torque, the engine filling the rest up to its limits, and writes the point.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import NamedTuple

import numpy as np

from ..components import engine, engine_thermal, motor, transmission, vehicle
from ..components.interpolation import KNOTS
from ..jit import called, compiled, inlined
from .declaration import CHASSIS, COMMON_POINT, Declaration, slots
from .loop import MIN_PIECE_S, SPEED_TOLERANCE_MPS, road_load, vehicle_effective_mass

# The engine's lumped warm-up model (``warm_up``): whether the vehicle file has one, its
# parameters, the air around it and the temperature a run starts at.
WARM_UP_PARAMETERS = ("thermal_model", "engine_heat_capacity_j_per_k", "engine_conductance_w_per_k",
                      "exhaust_fraction_at_low_speed", "exhaust_fraction_at_high_speed", "thermostat_c",
                      "cold_efficiency_offset_c", "cold_efficiency_lag_k", "cold_efficiency_minimum", "ambient_c",
                      "engine_temperature_initial_c")
CRANK_PARAMETERS = ("engine_idle_speed_rad_s", "engine_launch_speed_rad_s", "engine_max_speed_rad_s",
                    "crank_inertia_kg_m2", "engine_rev_rate_rad_s2", "fuel_lhv_j_per_g", "final_drive_scale",
                    "min_time_in_gear_s", "accessory_mechanical_w") + WARM_UP_PARAMETERS
CRANK_POINT = ("gear", "clutch", "engine_speed_rad_s", "engine_torque_nm", "gearbox_input_torque_nm",
               "engine_loss_w", "gearbox_loss_w", "clutch_loss_w", "crank_inertia_w", "engine_speed_end_rad_s",
               "wheel_speed_end_rad_s", "shift_reason", "cold_extra_fuel_rate_g_s")
CLUTCH_OPEN, CLUTCH_SLIPPING, CLUTCH_ENGAGED = 0, 1, 2  # the trace's clutch column
# Why the gear differs from the last step's (the trace's shift_reason column): the speed schedule
# up or down; a kick-down (the scheduled gear cannot deliver); a shift within the minimum time in
# gear because the engaged gear would over-rev; the gear for the speed chosen with the clutch out
# (stopping, coasting with the engine stopped, moving off; the run's first gear from neutral); a
# gear up from a kicked-down one, still below the schedule's, that now gives more (at full load
# the lower gear has run out of revs).
SHIFT_REASONS = ("none", "upshift_schedule", "downshift_schedule", "kickdown", "over_rev", "declutched",
                 "full_load_upshift")
NO_SHIFT, UPSHIFT, DOWNSHIFT, KICKDOWN, OVER_REV, DECLUTCHED, FULL_LOAD_UPSHIFT = range(7)
# the crank and wheel speeds at the end of the last step; the gear engaged, from 1 (0: clutch not
# engaged), and for how long; the last step's gear, engaged or not (0: neutral, at the start); the
# engine's temperature
CRANK_STATE = ("engine_speed_before_rad_s", "wheel_speed_before_rad_s", "engaged_gear", "time_in_gear_s",
               "gear_before", "engine_temperature_c")
CRANK_MODES = ("idle", "launch", "drive", "fuel_cut", "engine_off")
CRANK_LIMITS = ("none", "engine_torque", "engine_speed", "engine_stopped")
P = slots("P", CHASSIS + CRANK_PARAMETERS, __name__)
Pt = slots("Pt", COMMON_POINT + CRANK_POINT, __name__)
S = slots("S", CRANK_STATE, __name__)
IDLE, LAUNCH, DRIVE, FUEL_CUT, ENGINE_OFF = range(5)
NO_LIMIT, ENGINE_TORQUE, ENGINE_SPEED, ENGINE_STOPPED = range(4)
# Warm-start cells of the crank's look-ups: torque curves, fuel map (2), gearbox map (2), and the
# torque curves at idle (a restart's drag); a topology's own cells follow from CRANK_CELLS.
CURVE_CELL, FUEL_CELLS, GEARBOX_CELLS, IDLE_CELL = 0, (1, 2), (3, 4), 5
CRANK_CELLS = 6
# Pieces a step may be cut into: a hard stop within one step crosses every downshift speed and then
# the input's launch and idle speeds. With the loop's default of 4 the last piece, engaged at its
# mean speed, dragged the crank to rest (advisor_small_conventional from 15 m/s to rest in 1 s:
# the engine stalled, and restarted the next step on no energy, 417 J).
CRANK_MAX_PIECES = 16
LAUNCH_BISECTIONS = 30  # a knot interval of the engine map (≤ 100 rad/s) to below 1e-6 rad/s
GEARBOX_ITERATIONS = 4  # T_w = N·T_in − T_loss(T_w): the loss map's slope is far below 1, a few suffice


class CrankMaps(NamedTuple):
    """The tables the crank reads, SI; a topology's Maps has these fields (and more)."""

    engine_speed_rad_s: np.ndarray       # grid of the two torque curves
    engine_full_load_nm: np.ndarray
    engine_closed_throttle_nm: np.ndarray
    fuel_speed_rad_s: np.ndarray         # grid
    fuel_torque_nm: np.ndarray           # grid
    fuel_rate_g_s: np.ndarray            # [speed, torque]
    overall_ratios: np.ndarray           # gear × final drive
    upshift_speeds_mps: np.ndarray       # len(overall_ratios) − 1: gear k → k+1 (0-based) from this speed
    downshift_speeds_mps: np.ndarray     # the same length: gear k+1 → k below this speed (NaN: the default)
    gearbox_speed_rad_s: np.ndarray      # grid, wheel side
    gearbox_torque_nm: np.ndarray        # grid, wheel side
    gearbox_loss_nm: np.ndarray          # [gear, speed, torque], wheel side


def crank_maps(module: str, *fields: str) -> type:
    """A topology's Maps: the crank's tables (``CrankMaps``), then ``fields`` (arrays, SI), as a
    NamedTuple bound in ``module`` as ``Maps``."""
    names = (*CrankMaps._fields, *fields)
    maps = NamedTuple("Maps", [(name, np.ndarray) for name in names])
    maps.__module__ = module
    maps.__doc__ = f"Tables, SI, grids as components.interpolation.grid rows: {', '.join(names)}."
    return maps


def extends_crank(declaration: Declaration, maps_type: type) -> Declaration:
    """``declaration``, checked to open with the crank's slots, and its Maps with the crank's,
    with the crank's coded column (``shift_reason``, an event: a gear change)."""
    ok = (declaration.parameters[:len(CRANK_PARAMETERS)] == CRANK_PARAMETERS
          and declaration.point[:len(CRANK_POINT)] == CRANK_POINT
          and declaration.state[:len(CRANK_STATE)] == CRANK_STATE
          and declaration.modes[:len(CRANK_MODES)] == CRANK_MODES
          and declaration.limits[:len(CRANK_LIMITS)] == CRANK_LIMITS
          and maps_type._fields[:len(CrankMaps._fields)] == CrankMaps._fields)
    if not ok:
        raise ValueError(f"{declaration.kind}: a crank topology must open with the crank's slots and maps")
    return replace(declaration, codes=(*declaration.codes, ("shift_reason", SHIFT_REASONS)), event="shift_reason")


class Motion(NamedTuple):
    """The clutch's state and the crank's speeds over a step (``motion``)."""

    mode: int
    ratio: float
    input_speed_rad_s: float       # the gearbox input at mid-step
    input_nm: float                # asked of it
    gearbox_loss_nm: float
    start_rad_s: float             # the crank at the step's start (after a clutch closing or a restart)
    end_rad_s: float
    clutch_heat_w: float           # a closing clutch's heat
    blip_w: float                  # a rev-match's power
    cranking_w: float              # a restart's: the crank's kinetic energy to idle and its friction on the way
    friction_heat_w: float         # the engine's friction heat of a restart or a stop
    fuel_cut: bool                 # running down: no fuel
    wheel_end_rad_s: float


@inlined
def motion(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, gear: int, engine_on: bool, assist_nm: float,
           machine: tuple, state, dt_s: float, cells: np.ndarray) -> Motion:
    """The clutch and the crank's speeds for this wheel speed and torque in ``gear``.

    The clutch slips to launch (``launch_target``; ``assist_nm``, N·m: what a machine on the crank
    is asked to give of the torque, within its curve ``machine``, (speed grid, largest torque,
    torque scale), a zero scale for none), with the engine blipped to its launch speed; is engaged above
    idle; is otherwise open, the engine idling. Speeds at the step's start and end as well as its
    middle: the crank's kinetic energy changes between the two ends. Two events, whose energy
    does not depend on the step: an engine switched off stops, its flywheel's energy going into
    its friction; one switched on is first cranked to idle by the machine on its crankshaft (the
    starter): ½·J·ω_idle² plus its drag over the angle it turns spinning up at its rev rate,
    |T_ct(ω_idle)|·ω_idle²/(2·rev rate), drawn from the battery (``cranking_w``).
    """
    ratio = maps.overall_ratios[gear] * p[P.FINAL_DRIVE_SCALE]
    input_speed = wheel_speed_rad_s * ratio
    idle, inertia = p[P.ENGINE_IDLE_SPEED_RAD_S], inertia_kg_m2(p)
    wheel_start = state[S.WHEEL_SPEED_BEFORE_RAD_S]
    wheel_end = 2.0 * wheel_speed_rad_s - wheel_start
    previous = state[S.ENGINE_SPEED_BEFORE_RAD_S]
    if not engine_on:
        return Motion(ENGINE_OFF, ratio, input_speed, 0.0, 0.0, previous, 0.0, 0.0, 0.0, 0.0,
                      0.5 * inertia * previous * previous / dt_s, True, wheel_end)
    cranking_w = friction_w = 0.0
    if previous <= 0.0:  # stopped: a restart
        friction_w = restart_friction_j(p, maps, cells) / dt_s
        cranking_w = vehicle.kinetic_change_w(inertia, previous, idle, dt_s) + friction_w
        previous = idle
    loss = 0.0
    if wheel_speed_rad_s > 0.0:
        loss, (cells[3], cells[4]) = transmission.loss_torque(gear, wheel_speed_rad_s, wheel_torque_nm,
                                                              maps.gearbox_speed_rad_s, maps.gearbox_torque_nm,
                                                              maps.gearbox_loss_nm, (cells[3], cells[4]))
    input_nm = transmission.input_torque(wheel_torque_nm, ratio, loss)
    start, heat_w, blip_w, fuel_cut = previous, 0.0, 0.0, False
    input_acceleration = (wheel_end - wheel_start) * ratio / dt_s
    target = launch_target(p, maps, input_speed, input_nm, assist_nm, machine, previous, input_acceleration,
                           state[S.ENGAGED_GEAR] <= 0.0) if wheel_torque_nm > 0.0 else 0.0
    if input_speed < target:
        mode = LAUNCH  # the driver blips the engine to its launch speed (a rev-match, as below) and slips the clutch
        start, heat_w, blip_w = synchronise(p, previous, target, dt_s)
        end = target
    elif input_speed >= idle and wheel_speed_rad_s > 0.0:
        mode = DRIVE
        start, heat_w, blip_w = synchronise(p, previous, wheel_start * ratio, dt_s)
        end = wheel_end * ratio
    else:
        mode = IDLE
        end, fuel_cut = run_down(p, maps, previous, dt_s, cells)
        input_nm = 0.0
    if mode == IDLE:
        loss = 0.0
    return Motion(mode, ratio, input_speed, input_nm, loss, start, end, heat_w, blip_w, cranking_w, friction_w,
                  fuel_cut, wheel_end)


@inlined
def launch_target(p, maps, input_speed: float, input_nm: float, assist_nm: float, machine: tuple, previous: float,
                  input_acceleration: float, declutched: bool) -> float:
    """The engine speed, rad/s, at which the clutch slips for the crank to give the gearbox
    input's ``input_nm``, the machine ``assist_nm`` of it where its curve allows, or 0 where the
    clutch is let in (engaged). Below the launch speed a launch slips at that speed, raised as
    far as the torque asks (``launch_speed``: at full throttle, to the speed of the crank's peak
    torque), and lowered again as the torque asked falls. Above it, a clutch not engaged last
    step (``declutched``) is let in once the crank, turning with the gearbox input, gives what
    is asked and accelerates its own inertia with the car's (``input_acceleration``, rad/s²),
    or once the input has caught up with the engine (``previous``), which until then keeps its
    speed: the engine is not revved past both to slip on. A clutch let in the moment the input
    reached the engine stays in, the car falling behind where the crank cannot keep up, and a
    whole 1 s step whose input passed the engine had instead slipped at 332 rad/s, the engine
    revved for the few N·m of its own inertia (an Insight of 1,500 kg on a stop-and-go trace
    burnt 120.7 g at 1 s against 102.3 g at 0.01 s; now 101.0 g)."""
    launch = p[P.ENGINE_LAUNCH_SPEED_RAD_S]
    if input_speed < launch:
        return launch_speed(p, maps, input_nm, assist_nm, machine, launch)
    if not declutched or input_speed < p[P.ENGINE_IDLE_SPEED_RAD_S]:
        return 0.0
    engaged_nm = input_nm + inertia_kg_m2(p) * input_acceleration
    if spare_nm(p, maps, input_speed, assist_nm, machine) >= engaged_nm or previous <= input_speed:
        return 0.0
    return previous


@compiled
def crank_most_nm(p, maps, speed_rad_s: float, assist_nm: float, machine: tuple) -> float:
    """The most torque the crank gives at ``speed_rad_s``, N·m: the engine's full load (zero at
    and above the governed speed) and, of the ``assist_nm`` asked of the machine, what its curve
    allows there (a machine asked to load the crank adds nothing: a charge gives way to a launch,
    its strategy dropping it where the engine cannot carry both)."""
    most = engine.torque_curves(speed_rad_s, maps.engine_speed_rad_s, maps.engine_full_load_nm,
                                maps.engine_closed_throttle_nm, p[P.ENGINE_MAX_SPEED_RAD_S], 0)[0]
    speed_grid, machine_nm, scale = machine
    if assist_nm > 0.0 and scale > 0.0:
        most += min(assist_nm, scale * motor.torque_limit(speed_rad_s, speed_grid, machine_nm, 0)[0])
    return most


@compiled
def launch_speed(p, maps, clutch_nm: float, assist_nm: float, machine: tuple, lowest_rad_s: float) -> float:
    """The engine speed, rad/s, at which a driver slips the clutch to launch with ``clutch_nm``
    at the clutch: the lowest from ``lowest_rad_s`` up at which the crank has that much to spare
    (``spare_nm``), or, if it has it nowhere below the governed speed, the speed, of the engine
    map's knots, where it has the most, which a clutch slipping at a steady engine speed passes
    on. The engine alone peaks near its peak-torque speed; a machine whose torque falls with speed
    puts the crank's peak lower (the Insight's engine and IMA machine: 127 N·m at 1,745 rpm,
    against the engine's 90.8 at 4,582; Honda gives 123 N·m at 2,000 rpm). The speed rises
    continuously with the torque asked, so that neither a gram more of the car nor a shorter step
    turns a launch at one speed into one at another."""
    speed_grid = maps.engine_speed_rad_s
    below, peak = lowest_rad_s, lowest_rad_s
    best = spare_nm(p, maps, lowest_rad_s, assist_nm, machine)
    if best >= clutch_nm:
        return lowest_rad_s
    for k in range(speed_grid.shape[1]):
        speed = speed_grid[KNOTS, k]
        if not lowest_rad_s < speed < p[P.ENGINE_MAX_SPEED_RAD_S]:
            continue
        most = spare_nm(p, maps, speed, assist_nm, machine)
        if most >= clutch_nm:
            return lowest_speed_sparing(p, maps, clutch_nm, assist_nm, machine, below, speed)
        below = speed
        if most > best:
            peak, best = speed, most
    return peak


@compiled
def spare_nm(p, maps, speed_rad_s: float, assist_nm: float, machine: tuple) -> float:
    """What the crank has for the clutch at ``speed_rad_s``, N·m: its most (``crank_most_nm``)
    less the belt's accessories, P_acc/ω."""
    return crank_most_nm(p, maps, speed_rad_s, assist_nm, machine) - p[P.ACCESSORY_MECHANICAL_W] / speed_rad_s


@compiled
def lowest_speed_sparing(p, maps, clutch_nm: float, assist_nm: float, machine: tuple, short_rad_s: float,
                         enough_rad_s: float) -> float:
    """The speed between ``short_rad_s``, where the crank spares less than ``clutch_nm``
    (``spare_nm``), and ``enough_rad_s``, where it spares that much, at which it first does,
    rad/s, by bisection to a millionth of a rad/s (the speed returned spares it)."""
    for _ in range(LAUNCH_BISECTIONS):
        middle = 0.5 * (short_rad_s + enough_rad_s)
        if spare_nm(p, maps, middle, assist_nm, machine) >= clutch_nm:
            enough_rad_s = middle
        else:
            short_rad_s = middle
    return enough_rad_s


@inlined
def restart_friction_j(p, maps, cells: np.ndarray) -> float:
    """The engine's drag over the angle it turns while cranked to idle at its rev rate, J:
    |T_ct(ω_idle)|·ω_idle²/(2·rev rate)."""
    idle = p[P.ENGINE_IDLE_SPEED_RAD_S]
    _, closed, cells[IDLE_CELL] = engine.torque_curves(idle, maps.engine_speed_rad_s, maps.engine_full_load_nm,
                                                       maps.engine_closed_throttle_nm, p[P.ENGINE_MAX_SPEED_RAD_S],
                                                       cells[IDLE_CELL])
    return engine.cranking_drag_j(closed, idle, p[P.ENGINE_REV_RATE_RAD_S2])


@compiled
def run_up_s(p) -> float:
    """How long a restart takes to bring the crank to idle at the engine's rev rate, s."""
    return engine.run_up_s(p[P.ENGINE_IDLE_SPEED_RAD_S], p[P.ENGINE_REV_RATE_RAD_S2])


@inlined
def restart_energy_j(p, maps, cells: np.ndarray) -> float:
    """A restart's mechanical energy, J: the crank's ½·J·ω_idle² and its drag on the way."""
    idle = p[P.ENGINE_IDLE_SPEED_RAD_S]
    return 0.5 * inertia_kg_m2(p) * idle * idle + restart_friction_j(p, maps, cells)


@inlined
def operating_point(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, gear: int, m: Motion,
                    machine_nm: float, kept_nm: float, state, dt_s: float, point: np.ndarray,
                    cells: np.ndarray) -> tuple[bool, float]:
    """The crank's torques at mid-step, written to ``point`` (the crank's slots and the common
    ones but the battery's): the machine gives ``machine_nm`` (N·m, motoring > 0; braking, what
    it generates is given back before the engine is fired, but for ``kept_nm`` of it, ≤ 0: the
    accessories' charge at the battery's floor), the engine
    the rest of what the gearbox input and the crank's own loads ask, within its curves
    (a restart's cranking is the caller's to draw: ``Motion.cranking_w``), burning the warm
    map's fuel times a cold engine's ``cold_multiplier``. Returns (the torque asked was
    delivered, the machine's torque)."""
    engine_speed = 0.5 * (m.start_rad_s + m.end_rad_s)
    input_nm = m.input_nm
    inertia = inertia_kg_m2(p)
    inertia_w = vehicle.kinetic_change_w(inertia, m.start_rad_s, m.end_rad_s, dt_s)
    crank_load_nm = (p[P.ACCESSORY_MECHANICAL_W] + inertia_w) / engine_speed if engine_speed > 0.0 else 0.0
    full_load, closed, cells[0] = engine.torque_curves(engine_speed, maps.engine_speed_rad_s,
                                                       maps.engine_full_load_nm, maps.engine_closed_throttle_nm,
                                                       p[P.ENGINE_MAX_SPEED_RAD_S], cells[0])
    mode, limit = m.mode, NO_LIMIT
    if mode == ENGINE_OFF:
        engine_nm, machine_nm = 0.0, 0.0
        if wheel_torque_nm > 0.0:
            limit = ENGINE_STOPPED  # the strategy keeps it stopped (its minimum off time): nothing drives
    else:
        engine_nm = input_nm + crank_load_nm - machine_nm
    fuel_cut = m.fuel_cut and engine_nm <= 0.0  # running down, unless a generator's load needs it fired
    if mode == DRIVE and wheel_torque_nm < 0.0 and machine_nm < 0.0 and engine_nm > closed:
        # braking: regeneration is given back before the engine would be fired to brake less
        give_back = max(min(engine_nm - closed, kept_nm - machine_nm), 0.0)
        machine_nm, engine_nm = machine_nm + give_back, engine_nm - give_back
    feasible = True
    over_revved = mode == DRIVE and m.end_rad_s > p[P.ENGINE_MAX_SPEED_RAD_S] * (1.0 + 1e-9)
    if over_revved:
        full_load = 0.0  # a step that ends past the governed speed: the governor gives nothing past it
    if engine_nm > full_load and mode != IDLE:  # idling, the engine carries only its own small load
        feasible = False
        limit = ENGINE_SPEED if engine_speed >= p[P.ENGINE_MAX_SPEED_RAD_S] or over_revved else ENGINE_TORQUE
        engine_nm = full_load
    elif engine_nm <= closed and mode == DRIVE:
        engine_nm = closed  # braking harder than the engine drags: fuel cut, friction brakes do the rest
        fuel_cut, mode = True, FUEL_CUT
    elif engine_nm <= closed:
        fuel_cut = True  # declutched above idle: the flywheel's energy goes into the engine's friction
    loss = m.gearbox_loss_nm
    if mode == IDLE or mode == ENGINE_OFF:
        wheel_torque_nm, loss, input_nm = 0.0, 0.0, 0.0
    elif engine_nm != input_nm + crank_load_nm - machine_nm:
        input_nm = engine_nm + machine_nm - crank_load_nm
        if mode == LAUNCH:
            input_nm = max(input_nm, 0.0)  # a slipping clutch carries torque from the engine only
            engine_nm = input_nm + crank_load_nm - machine_nm
        wheel_torque_nm = output_torque(input_nm, m.ratio, gear, wheel_speed_rad_s, wheel_torque_nm, maps, cells)
        loss = transmission.wheel_torque(input_nm, m.ratio, 0.0, wheel_speed_rad_s) - wheel_torque_nm

    fuel_g_s = 0.0
    if not fuel_cut:
        fuel_g_s, (cells[1], cells[2]) = engine.fuel_rate(engine_speed, engine_nm, maps.fuel_speed_rad_s,
                                                          maps.fuel_torque_nm, maps.fuel_rate_g_s,
                                                          (cells[1], cells[2]))
    if m.blip_w > 0.0:
        fuel_g_s += blip_fuel_rate(p, maps, engine_speed, m.blip_w, cells)
    warm_fuel_g_s = fuel_g_s
    fuel_g_s *= cold_multiplier(p, state)
    fuel_w = fuel_g_s * p[P.FUEL_LHV_J_PER_G]
    previous = state[S.ENGINE_SPEED_BEFORE_RAD_S]
    point[Pt.WHEEL_TORQUE_NM] = wheel_torque_nm
    point[Pt.MODE] = mode
    point[Pt.LIMIT] = limit
    point[Pt.FUEL_RATE_G_S] = fuel_g_s
    point[Pt.COLD_EXTRA_FUEL_RATE_G_S] = fuel_g_s - warm_fuel_g_s
    point[Pt.FUEL_W] = fuel_w
    point[Pt.ACCESSORY_W] = p[P.ACCESSORY_MECHANICAL_W] if mode != ENGINE_OFF else 0.0
    point[Pt.GEAR] = gear + 1
    point[Pt.CLUTCH] = (CLUTCH_ENGAGED if mode == DRIVE or mode == FUEL_CUT else
                        CLUTCH_SLIPPING if mode == LAUNCH else CLUTCH_OPEN)
    point[Pt.ENGINE_SPEED_RAD_S] = engine_speed
    point[Pt.ENGINE_TORQUE_NM] = engine_nm
    point[Pt.GEARBOX_INPUT_TORQUE_NM] = input_nm
    point[Pt.ENGINE_LOSS_W] = fuel_w - engine_nm * engine_speed - m.blip_w + m.friction_heat_w
    point[Pt.GEARBOX_LOSS_W] = loss * wheel_speed_rad_s
    slip_w = transmission.clutch_slip_loss_w(input_nm, engine_speed, m.input_speed_rad_s) if mode == LAUNCH else 0.0
    point[Pt.CLUTCH_LOSS_W] = slip_w + m.clutch_heat_w
    point[Pt.CRANK_INERTIA_W] = vehicle.kinetic_change_w(inertia, previous, m.end_rad_s, dt_s)
    point[Pt.ENGINE_SPEED_END_RAD_S] = m.end_rad_s
    point[Pt.WHEEL_SPEED_END_RAD_S] = m.wheel_end_rad_s
    return feasible, machine_nm


@inlined
def output_torque(input_nm: float, ratio: float, gear: int, wheel_speed_rad_s: float, first_guess_nm: float,
                  maps, cells: np.ndarray) -> float:
    """Wheel torque, N·m, for a gearbox input torque: the root of T_w = N·T_in − T_loss(ω_w, T_w),
    the loss read where the map is tabulated, at the output."""
    out = first_guess_nm
    for _ in range(GEARBOX_ITERATIONS):
        loss, (cells[3], cells[4]) = transmission.loss_torque(gear, wheel_speed_rad_s, out, maps.gearbox_speed_rad_s,
                                                              maps.gearbox_torque_nm, maps.gearbox_loss_nm,
                                                              (cells[3], cells[4]))
        out = transmission.wheel_torque(input_nm, ratio, loss, wheel_speed_rad_s)
    return out


@compiled
def inertia_kg_m2(p) -> float:
    """The crank's moment of inertia: engine and machine rotor, plus the gear-dependent part of
    a mass factor M·(1 + c₀ + c₂·N²) (the thesis's eq. 22) as the crank inertia it stands for,
    J = c₂·M·r², since J·N²/r² = c₂·M·N²."""
    return p[P.CRANK_INERTIA_KG_M2] + p[P.MASS_FACTOR_PER_RATIO_SQUARED] * p[P.MASS_KG] * p[P.WHEEL_RADIUS_M] ** 2


@inlined
def run_down(p, maps, previous: float, dt_s: float, cells: np.ndarray) -> tuple[float, bool]:
    """Engine speed, rad/s, at the end of a step declutched: above idle it coasts down with the
    fuel cut at the rate its drag and the accessories slow it, J·dω/dt = T_ct(ω) − P_acc/ω, to
    idle. (Dropping to idle at once would burn no fuel for one step, however short the step.)
    Also whether it coasts all the step, reaching idle at its end at the latest (the fuel cut
    throughout): ``run_down_share`` ends a piece where it reaches idle."""
    idle = p[P.ENGINE_IDLE_SPEED_RAD_S]
    if previous <= idle or inertia_kg_m2(p) <= 0.0:
        return idle, False
    reached = previous - run_down_rate(p, maps, previous, cells[CURVE_CELL]) * dt_s
    return max(idle, reached), reached >= idle * (1.0 - 1e-9)


@inlined
def run_down_rate(p, maps, speed_rad_s: float, cell: int) -> float:
    """How fast a declutched engine slows with its fuel cut, rad/s²: (P_acc/ω − T_ct(ω))/J."""
    closed = engine.torque_curves(speed_rad_s, maps.engine_speed_rad_s, maps.engine_full_load_nm,
                                  maps.engine_closed_throttle_nm, p[P.ENGINE_MAX_SPEED_RAD_S], cell)[1]
    return (p[P.ACCESSORY_MECHANICAL_W] / speed_rad_s - closed) / inertia_kg_m2(p)


@inlined
def run_down_share(p, maps, state, v: float, v_next: float, dt_s: float) -> float:
    """The share of the step at which an engine running down declutched (above idle, the car
    slowing or standing with the gearbox input below idle) reaches idle and its fuel comes back
    on; NaN if it does not within the step. Without the cut a long step would spread the run-down
    over all of it, the flywheel's energy feeding the idle in place of the fuel cut."""
    previous, idle = state[S.ENGINE_SPEED_BEFORE_RAD_S], p[P.ENGINE_IDLE_SPEED_RAD_S]
    if previous <= idle or v_next > v or inertia_kg_m2(p) <= 0.0:
        return np.nan
    gear = schedule_gear(p, maps, v, int(state[S.ENGAGED_GEAR]) - 1)
    if v / p[P.WHEEL_RADIUS_M] * maps.overall_ratios[gear] * p[P.FINAL_DRIVE_SCALE] >= idle:
        return np.nan
    share = (previous - idle) / (run_down_rate(p, maps, previous, 0) * dt_s)
    return share if 0.0 < share < 1.0 else np.nan


@compiled
def synchronise(p, previous: float, input_start: float, dt_s: float) -> tuple[float, float, float]:
    """The crank's speed jumping from ω₀ to ω₁: the clutch closing on a gearbox input turning at
    another speed (a gear change, engaging after coasting declutched), or the engine blipped to
    its launch speed. Returns (ω₁, rad/s; the clutch's heat, W; the engine's rev-match power, W),
    each the step's share of the event.

    Engine faster, the flywheel's ½·J·(ω₀² − ω₁²) goes into the clutch as it closes. Engine
    slower, the driver blips the throttle with the clutch open to bring it up to ω₁
    (``blip_fuel_rate`` prices that). Neither pushes on the car, so neither depends on how long
    the step is.
    """
    stored_w = vehicle.kinetic_change_w(inertia_kg_m2(p), previous, input_start, dt_s)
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


@inlined
def schedule_gear(p, maps, speed_mps: float, engaged: int) -> int:
    """The speed schedule's gear (0-based) at ``speed_mps`` from the gear engaged (−1: none): up
    from a gear's upshift speed, down below its downshift speed, kept in between (so a car at a
    steady speed does not hunt between two gears); with no gear engaged, the gear for the speed
    by the upshift speeds (1st from rest). Up, too, from a gear that would turn the engine at its
    governed speed or faster, as a driver shifts at the rev limit (``gear_boundary`` ends a
    piece of the step where it is reached)."""
    up = maps.upshift_speeds_mps
    if engaged < 0:
        gear = transmission.gear_for_speed(speed_mps, up)
    else:
        gear = engaged
        while gear < up.shape[0] and speed_mps >= up[gear]:
            gear += 1
        while gear > 0 and speed_mps < downshift_speed_mps(p, maps, gear - 1):
            gear -= 1
    while gear < up.shape[0] and governed_speed_mps(p, maps, gear) <= speed_mps:
        gear += 1
    return gear


@inlined
def downshift_speed_mps(p, maps, k: int) -> float:
    """The speed, m/s, below which gear k + 1 (0-based) is shifted down to gear k: the vehicle
    file's, or where it gives none (NaN in the Maps) the default for this car's parameters
    (``transmission.default_downshift_speed``)."""
    given = maps.downshift_speeds_mps[k]
    if given == given:  # not NaN
        return given
    return transmission.default_downshift_speed(maps.upshift_speeds_mps[k],
                                                maps.overall_ratios[k + 1] * p[P.FINAL_DRIVE_SCALE],
                                                p[P.ENGINE_LAUNCH_SPEED_RAD_S], p[P.WHEEL_RADIUS_M])


@inlined
def governed_speed_mps(p, maps, gear: int) -> float:
    """The car's speed, m/s, at which ``gear`` (0-based) turns the engine at its governed speed."""
    return p[P.ENGINE_MAX_SPEED_RAD_S] * p[P.WHEEL_RADIUS_M] / (maps.overall_ratios[gear] * p[P.FINAL_DRIVE_SCALE])


@inlined
def scheduled_gear(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, state) -> tuple[int, bool, int]:
    """(the gear, 0-based; whether the driver may shift now; why it is not the last step's, a
    ``SHIFT_REASONS`` code). The schedule's gear (``schedule_gear``), except that a driver braking
    does not shift down: the gear is held until the clutch opens at idle. A gear, once engaged,
    is kept for at least ``min_time_in_gear_s`` unless it would over-rev the engine (a driver does
    not shift twice in a second)."""
    engaged = int(state[S.ENGAGED_GEAR]) - 1
    gear = schedule_gear(p, maps, wheel_speed_rad_s * p[P.WHEEL_RADIUS_M], engaged)
    if wheel_torque_nm < 0.0:
        gear = max(gear, engaged)
    reason = DECLUTCHED if engaged < 0 else UPSHIFT if gear > engaged else DOWNSHIFT
    settled = engaged < 0 or state[S.TIME_IN_GEAR_S] >= p[P.MIN_TIME_IN_GEAR_S] - 1e-9
    if not settled:
        if wheel_speed_rad_s * maps.overall_ratios[engaged] * p[P.FINAL_DRIVE_SCALE] >= p[P.ENGINE_MAX_SPEED_RAD_S]:
            reason = OVER_REV
        else:
            gear = engaged
    if gear + 1 == state[S.GEAR_BEFORE]:
        reason = NO_SHIFT
    return gear, settled, reason


@compiled
def record_shift(state, scheduled: int, reason: int, point: np.ndarray) -> None:
    """The shift reason of the gear a strategy left in ``point``: none if it is the last step's;
    below the scheduled gear (0-based), a kick-down, or a full-load upshift if it is above the
    last step's gear; else the schedule's ``reason``."""
    gear, before = point[Pt.GEAR], state[S.GEAR_BEFORE]
    if gear == before:
        reason = NO_SHIFT
    elif gear < scheduled + 1:
        reason = FULL_LOAD_UPSHIFT if 0.0 < before < gear else KICKDOWN
    point[Pt.SHIFT_REASON] = reason


@inlined
def crossing(v: float, v_next: float, candidate: float, best: float) -> float:
    """``candidate`` if it lies strictly between ``v`` and ``v_next`` and nearer ``v`` than
    ``best`` (NaN: none yet), else ``best``: how a ``boundary`` picks the first one crossed."""
    low, high = min(v, v_next), max(v, v_next)
    if low < candidate < high and not (abs(candidate - v) >= abs(best - v)):
        return candidate
    return best


@inlined
def gear_boundary(p, maps, state, v: float, v_next: float) -> float:
    """The first speed between ``v`` and ``v_next`` where the schedule changes gear (an upshift
    or a downshift speed, or the engine's governed speed in a gear) or the clutch changes state
    (the input shaft at the engine's idle or launch speed), NaN if none."""
    edge = np.nan
    for k in range(maps.upshift_speeds_mps.shape[0]):
        edge = crossing(v, v_next, maps.upshift_speeds_mps[k], edge)
        edge = crossing(v, v_next, downshift_speed_mps(p, maps, k), edge)
    r = p[P.WHEEL_RADIUS_M]
    engaged = int(state[S.ENGAGED_GEAR]) - 1
    for speed in (v, v_next):
        for gear in (schedule_gear(p, maps, speed, engaged), engaged):
            if gear >= 0:
                ratio = maps.overall_ratios[gear] * p[P.FINAL_DRIVE_SCALE]
                edge = crossing(v, v_next, p[P.ENGINE_IDLE_SPEED_RAD_S] * r / ratio, edge)
                edge = crossing(v, v_next, p[P.ENGINE_LAUNCH_SPEED_RAD_S] * r / ratio, edge)
                edge = crossing(v, v_next, governed_speed_mps(p, maps, gear), edge)
    return edge


@inlined
def speed_share(v: float, v_next: float, edge: float) -> float:
    """The share of a step, the trace linear over it, at which its speed reaches ``edge`` (NaN: never)."""
    return (edge - v) / (v_next - v) if edge == edge and v_next != v else np.nan


@inlined
def earliest(a: float, b: float) -> float:
    """The smaller share, NaN standing for none."""
    return b if a != a or b < a else a


@inlined
def settle_share(p, state, dt_s: float) -> float:
    """The share of the step at which the gear engaged has been held its minimum time
    (``scheduled_gear``), NaN if not within the step: from there the driver may shift again. A
    shift held back by that time, or a kick-down the gear's full load now asks for, is made there,
    as a fine step makes it, not at the next step (the `thesis` set on LA92 kicked down from 2nd
    at 975.15 and 1,038.38 s, the moment 2nd's second ran out, a step later at 1 s)."""
    if state[S.ENGAGED_GEAR] <= 0.0:
        return np.nan
    share = (p[P.MIN_TIME_IN_GEAR_S] - state[S.TIME_IN_GEAR_S]) / dt_s
    return share if 0.0 < share < 1.0 else np.nan


@inlined
def crank_boundary(p, maps, state, v: float, v_next: float, dt_s: float) -> float:
    """The first share of the step at which a gear or the clutch changes (``gear_boundary``) or the
    driver may shift again (``settle_share``), NaN if none."""
    return earliest(earliest(speed_share(v, v_next, gear_boundary(p, maps, state, v, v_next)),
                             run_down_share(p, maps, state, v, v_next, dt_s)), settle_share(p, state, dt_s))


@compiled
def declutch_s(p, point: np.ndarray, dt_s: float) -> float:
    """The time into a piece, s, at which a crank engaged at its mean speed falls to idle, less
    MIN_PIECE_S (the loop ends the piece that much past it); NaN if it ends at idle or above. The
    crank turns with the gearbox input, linear in time from ω₀ = 2·ω_mid − ω₁ to ω₁: it reaches
    ω_idle at dt·(ω₀ − ω_idle)/(ω₀ − ω₁). Past it the driver declutches; a piece engaged to its end
    had dragged the engine below idle, to rest on a hard stop."""
    if point[Pt.CLUTCH] != CLUTCH_ENGAGED:
        return np.nan
    idle, end = p[P.ENGINE_IDLE_SPEED_RAD_S], point[Pt.ENGINE_SPEED_END_RAD_S]
    start = 2.0 * point[Pt.ENGINE_SPEED_RAD_S] - end
    if not end < idle * (1.0 - 1e-9) or start <= idle:
        return np.nan
    return max(dt_s * (start - idle) / (start - end) - MIN_PIECE_S, 0.0)


def gear_crossing(strategy, advance):
    """The ``crossing`` (``loop.compile_loop``) of a strategy that chooses the gear on this crank:
    the time into a piece at which the gear the strategy chose at the piece's mean speed stops
    being the one it would choose at that instant, NaN if it is the same throughout; first, where
    a piece engaged to its end falls to idle (``declutch_s``).

    A step is evaluated at its mean speed, and a gear that delivers there may not at the step's
    start (the car slower: the engine's full load lower, the road load less but the same
    acceleration asked) or its end: a fine step kicks down the moment the gear stops delivering,
    then holds the lower gear its minimum time, where a 1 s step evaluated at its mean had not
    kicked down at all (the Insight on US06: 517 to 519 s in 2nd at the battery's power limit,
    where a fine step, short in 2nd from 517.91 s, kicks down to 1st). The strategy is asked at
    an instant as a fine step asks it: a piece of MIN_PIECE_S from the speed the car has there,
    with the acceleration and grade of the piece (``gear_at``): the piece's mean acceleration, not
    the one a fine step's driver asks there, which is higher at its start where the car is behind
    the trace (its kick-down at 14 s, 1.85 against 2.05 m/s², is still a step late at 1 s). Asked
    only of a piece that reached its aim with the clutch engaged and the wheels driven, its point
    at a binding limit or in a gear below the schedule's (a kick-down still in force): a gear
    changes within a piece only where it stops or starts delivering, and the speed schedule's
    changes are ``boundary``'s. The second: a 1 s step of the `thesis` set on SC03 at 288 s,
    asked its mean's 605 N·m at 13.7 m/s, stayed in 1st, where 2nd at full load gives 603 N·m and
    a fine step is back in 2nd from 288.00 s (1.55 g more fuel in that step; on LA92 such steps
    had summed to −0.55 % of the cycle's fuel, now −0.05 %). The common piece costs a comparison
    or two. Not of a piece that fell behind: its strategy has
    already gone down the gears for the one that gives the most (or may not shift yet), so the
    powertrain, not the gear's choice, binds it.

    If the gear chosen at the piece's start differs from the piece's, the piece is cut there
    (0: the loop ends it MIN_PIECE_S in, and that short piece, evaluated at its start, makes
    the start's choice); else, or if the start's choice then holds to the piece's end, at the
    first instant the choice departs from the start's, found by bisection to half of
    MIN_PIECE_S (the loop ends the piece MIN_PIECE_S past it, so the next one starts past the
    change)."""
    choose = called(strategy)

    @compiled
    def gear_at(p, maps, state, point, dt_s, t, v, v_next, aim, grade, spare_point, spare_u, saved, cells):
        """The gear (from 1) the strategy chooses ``t`` into a piece of ``dt_s`` from ``v`` to
        ``v_next``, asked for ``aim``: over MIN_PIECE_S from the speed there, at the piece's
        acceleration asked, M_eff·(aim − v)/dt plus the road load on its grade. Past the start the
        state is the one the piece leaves there: the topology's ``advance`` over ``t`` (SOC, time
        in gear, temperature), the wheels and the crank at their speeds then (the piece's own
        change, linear within it). ``state`` is restored from ``saved``."""
        r = p[P.WHEEL_RADIUS_M]
        share = t / dt_s
        speed = v + (v_next - v) * share
        for s in range(saved.shape[0]):
            saved[s] = state[s]
        if t > 0.0:
            advance(p, maps, state, point, t)
            state[S.WHEEL_SPEED_BEFORE_RAD_S] = speed / r
            start = 2.0 * point[Pt.ENGINE_SPEED_RAD_S] - point[Pt.ENGINE_SPEED_END_RAD_S]
            state[S.ENGINE_SPEED_BEFORE_RAD_S] = start + (point[Pt.ENGINE_SPEED_END_RAD_S] - start) * share
        accel = (aim - v) / dt_s
        middle = speed + 0.5 * accel * MIN_PIECE_S
        f_roll, f_aero, f_grade = road_load(p, middle, grade)
        force = vehicle_effective_mass(p) * accel + f_roll + f_aero + f_grade
        choose(p, maps, middle / r, force * r, state, MIN_PIECE_S, spare_u, spare_point, cells)
        for s in range(saved.shape[0]):
            state[s] = saved[s]
        return spare_point[Pt.GEAR]

    @inlined
    def crossing(p, maps, state, point, dt_s, v, v_next, aim, grade, spare_point, spare_u, saved, cells):
        stall_s = declutch_s(p, point, dt_s)
        if stall_s == stall_s:  # (not NaN)
            return stall_s
        if point[Pt.CLUTCH] != CLUTCH_ENGAGED or point[Pt.WHEEL_TORQUE_NM] <= 0.0 or dt_s < 3.0 * MIN_PIECE_S \
                or v_next < aim - SPEED_TOLERANCE_MPS * (1.0 + aim):
            return np.nan
        if point[Pt.LIMIT] == NO_LIMIT and point[Pt.GEAR] >= 1.0 + schedule_gear(
                p, maps, 0.5 * (v + v_next), int(state[S.ENGAGED_GEAR]) - 1):
            return np.nan
        gear = point[Pt.GEAR]
        first = gear_at(p, maps, state, point, dt_s, 0.0, v, v_next, aim, grade, spare_point, spare_u, saved, cells)
        last_s = dt_s - MIN_PIECE_S
        if gear_at(p, maps, state, point, dt_s, last_s, v, v_next, aim, grade, spare_point, spare_u, saved,
                   cells) == first:
            return np.nan if first == gear else 0.0
        low, high = 0.0, last_s
        while high - low > 0.5 * MIN_PIECE_S:
            middle = 0.5 * (low + high)
            if gear_at(p, maps, state, point, dt_s, middle, v, v_next, aim, grade, spare_point, spare_u, saved,
                       cells) == first:
                low = middle
            else:
                high = middle
        return low

    return crossing


@inlined
def advance(p, maps, state, point: np.ndarray, dt_s: float) -> None:
    """The crank's speed (its kinetic energy carries over to the next step), the wheels', the
    gear engaged (a change of gear is a clutch event, ``synchronise``) and for how long, the
    gear chosen, engaged or not, and the engine's temperature (``warm_up``)."""
    warm_up(p, maps, state, point, dt_s)
    state[S.ENGINE_SPEED_BEFORE_RAD_S] = point[Pt.ENGINE_SPEED_END_RAD_S]
    state[S.WHEEL_SPEED_BEFORE_RAD_S] = point[Pt.WHEEL_SPEED_END_RAD_S]
    gear = point[Pt.GEAR] if point[Pt.CLUTCH] == CLUTCH_ENGAGED else 0.0
    # the piece ran in its gear throughout (chosen at its start): a change leaves dt, not 0
    state[S.TIME_IN_GEAR_S] = state[S.TIME_IN_GEAR_S] + dt_s if gear == state[S.ENGAGED_GEAR] else dt_s
    state[S.ENGAGED_GEAR] = gear
    state[S.GEAR_BEFORE] = point[Pt.GEAR]


def initial_state(parameters: np.ndarray, idle_speed_rad_s: float, speed_mps: float) -> list[float]:
    """The crank's state at the start of a run: the engine turning at ``idle_speed_rad_s``,
    declutched, in neutral, the car at the cycle's first speed, the engine warm unless the run
    says otherwise (``initial_temperature``)."""
    return [idle_speed_rad_s, speed_mps / parameters[P.WHEEL_RADIUS_M], 0.0, 0.0, 0.0, initial_temperature(parameters)]


@compiled
def initial_temperature(parameters: np.ndarray) -> float:
    """The engine's temperature at a run's start, °C: the run's, with a warm-up model; else warm."""
    if parameters[P.THERMAL_MODEL] > 0.0:
        return parameters[P.ENGINE_TEMPERATURE_INITIAL_C]
    return parameters[P.THERMOSTAT_C]


# --- the engine's warm-up ----------------------------------------------------------------------

@inlined
def cold_multiplier(p, state) -> float:
    """Fuel of the engine at its temperature over the warm map's (1 without a warm-up model)."""
    if p[P.THERMAL_MODEL] <= 0.0:
        return 1.0
    return engine_thermal.cold_fuel_multiplier(state[S.ENGINE_TEMPERATURE_C], p[P.THERMOSTAT_C],
                                               p[P.COLD_EFFICIENCY_OFFSET_C], p[P.COLD_EFFICIENCY_LAG_K],
                                               p[P.COLD_EFFICIENCY_MINIMUM])


@inlined
def warm_up(p, maps, state, point: np.ndarray, dt_s: float) -> None:
    """The engine's temperature after the step, from its lumped warm-up model
    (``engine_thermal.temperature_step``, heated by the engine's loss); without one it stays warm.
    An engine whose speed is not modelled (NaN: FASTSim's lumped one) sends the exhaust its
    share at the lowest speed."""
    if p[P.THERMAL_MODEL] <= 0.0:
        return
    low, high = maps.fuel_speed_rad_s[KNOTS, 0], maps.fuel_speed_rad_s[KNOTS, -1]
    speed = point[Pt.ENGINE_SPEED_RAD_S]
    share = engine_thermal.exhaust_fraction(speed if not math.isnan(speed) else low, low, high,
                                            p[P.EXHAUST_FRACTION_AT_LOW_SPEED], p[P.EXHAUST_FRACTION_AT_HIGH_SPEED])
    state[S.ENGINE_TEMPERATURE_C] = engine_thermal.temperature_step(
        state[S.ENGINE_TEMPERATURE_C], point[Pt.ENGINE_LOSS_W], share, p[P.ENGINE_CONDUCTANCE_W_PER_K],
        p[P.ENGINE_HEAT_CAPACITY_J_PER_K], p[P.AMBIENT_C], p[P.THERMOSTAT_C], dt_s)
