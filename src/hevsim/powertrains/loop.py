"""The one forward-facing loop every topology runs on: driver → strategy (which calls the
topology's ``evaluate``) → brakes → integrate → account.

Each step is evaluated at its mean speed, the midpoint rule: the driver asks the wheels for the
torque that takes the car from this step's speed to the trace's next one, M_eff·(v₁ − v₀)/dt
plus the road load at (v₀ + v₁)/2, and the powertrain delivers it at that mean speed, so fuel,
shaft powers and speeds all belong to the same instant. Where the powertrain cannot deliver it,
the car falls behind: the next speed is then the fastest one it can deliver, found by
bisection, and the point records the limit that bound. Where the powertrain brakes less than
asked, the friction brakes do the rest. Every step is thus the powertrain's own operating point
at the speeds it moves between, so the energy balance closes to round-off without being built
to close: each loss comes from its own model.

Every power is recorded once per step; the totals, the trace and the energy balance are
generated from the topology's declaration (``declaration.py``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..components import brakes, vehicle
from ..components.interpolation import grid, interp1
from ..jit import compiled, compiled_for_threads, inlined
from .declaration import COMMON_POINT, EXTRA_TOTALS, LOOP_COLUMNS, Declaration

# Bisections for a step the powertrain cannot fully drive: from a bracket of at most the trace's
# speed, 45 halvings reach 1e-11 m/s.
MAX_BISECTIONS = 60
SPEED_TOLERANCE_MPS = 1e-11
STANDSTILL_MPS = 1e-9
MAX_PIECES = 4  # by default a step is cut into at most this many pieces at its choices' boundaries
# No piece is shorter than this, s: a boundary this near a piece's end is taken at that end (a
# choice changes up to a millisecond early or late). A piece of 1e-14 s, cut where a speed a
# rounding error from a threshold crosses it, turns the crank's rounding-sized speed mismatch into
# 1e5 rad/s² the powertrain cannot deliver, and the car falls behind the trace for it.
MIN_PIECE_S = 1e-3
# How many times a piece is evaluated again, shorter, where its own evaluation shows a choice
# changing within it (``crossing``): the first cut from the piece's own rate, a second from the
# shorter piece's, whose mean speed differs.
MAX_RECUTS = 2
# The time constant, s, with which the driver closes a gap to the trace after falling behind.
# Closing it within one step, whatever the step, would make a 0.01 s step ask for a hundred times
# the acceleration a 1 s step asks for, and a driver does neither: a second, the trace's own
# resolution. A gap opened by one piece of a step is closed so too, over the rest of the step.
CATCH_UP_S = 1.0


def compile_loop(declaration: Declaration, strategy, boundary, advance, max_pieces: int = MAX_PIECES, crossing=None):
    """The loop for one (topology, strategy), its trace a flag of each run, cutting a step into
    at most ``max_pieces`` (a constant of the compiled code: a larger one makes every topology's
    loop slower, so only a strategy that needs more pieces asks for them).

    ``strategy(p, maps, wheel_speed_rad_s, wheel_torque_nm, state, dt_s, u, point, cells)``
    chooses the control ``u`` (the topology's declared controls), calling the topology's
    ``evaluate`` as often as it likes, and leaves the chosen operating point in ``point``.
    ``boundary(p, maps, state, v, v_next, dt_s)`` is the first share of the step, strictly
    between 0 and 1, at which the strategy's or the topology's discrete choices change (a gear,
    a clutch state), NaN if none: the loop ends a piece of the step there, so that a choice
    changes where the trace makes it change, not at the next step.
    ``advance(p, maps, state, point, dt_s)`` moves the topology's state on.
    ``crossing(p, maps, state, point, dt_s, v, v_next, aim, grade, spare_point, spare_u, saved, cells)``
    (default: none) is the time, s, into a piece just evaluated (from ``v`` to ``v_next``, asked for
    ``aim``, on ``grade``) at which its own flows carry the state to where a choice changes (a SOC
    threshold) or the choice made at its mean speed stops being the one made at that instant (a
    kick-down), NaN if none within it: what ``boundary`` can only predict before the piece, from
    the state; the loop then evaluates the piece again, ending it just past that time. It may
    evaluate the powertrain into ``spare_point`` and ``spare_u`` and keep a copy of the state in
    ``saved`` (a second row of the scratch, ``Layout.n_scratch``), and must leave ``state`` as it
    found it. The declaration's column numbers are constants of the compiled code.
    """
    crossing = no_crossing if crossing is None else crossing
    lay = declaration.layout
    col = {c: i for i, c in enumerate(declaration.columns)}
    c_time, c_des, c_speed, c_accel, c_dist, c_grade, c_asked, c_fric_n, c_fric, c_roll, c_aero, c_grade_w, \
        c_kinetic, c_out, c_in, c_in_braking = (col[c] for c in LOOP_COLUMNS)
    c_wheel, c_mode, c_limit = (col[c] for c in COMMON_POINT[:3])
    c_terminal = col["battery_terminal_w"]
    # what a topology has or not is a constant of its compiled code (slot 0 stands in where it has not)
    has_current, c_current = "battery_current_a" in col, col.get("battery_current_a", 0)
    has_gear, c_gear = lay.gear_at >= 0, col.get("gear", 0)
    gear_at, last_gear = max(lay.gear_at, 0), lay.n_gear_slots - 1
    has_running = "engine_running" in declaration.state
    s_running = declaration.state.index("engine_running") if has_running else 0
    point_at, point_end, state_at, n_state = lay.point_at, lay.point_at + lay.n_point, lay.state_at, lay.n_state
    n_columns = lay.n_columns
    control_at, control_end = lay.control_at, lay.control_at + lay.n_controls
    flow_columns = lay.flow_columns
    state_columns = tuple(range(lay.state_at, lay.state_at + lay.n_state))
    other_columns = tuple(c for c in range(lay.n_columns) if c not in flow_columns and c not in state_columns)
    extra = {name: lay.extra_at + i for i, name in enumerate(EXTRA_TOTALS)}
    t_distance, t_error_max, t_error_sq, t_outside, t_out_ah, t_in_ah, t_starts = (extra[name] for name in EXTRA_TOTALS)
    mode_at, limit_at, state_totals_at = lay.mode_at, lay.limit_at, lay.state_totals_at
    wheel_positive_at, wheel_braking_at = lay.wheel_positive_at, lay.wheel_braking_at
    event_column = lay.event_column

    @inlined
    def attempt(p, maps, v, v_next, distance, dt_s, state, u, point, cells, grade_distance_m, grade, grade_cell):
        """Ask the powertrain for the step from ``v`` to ``v_next``: the road load at the mean
        speed, where the car is at mid-step, and the force that makes that change; parked (both
        speeds zero), no force: the brakes hold the car. Returns (delivered?, force asked N,
        rolling, aerodynamic and grade forces N, grade, cell)."""
        r = p[6]
        force_asked, f_roll, f_aero, f_grade, theta, grade_cell = road_demand(p, v, v_next, distance, dt_s,
                                                                               grade_distance_m, grade, grade_cell)
        if v <= 0.0 and v_next <= 0.0:
            force_asked = f_roll = f_aero = f_grade = 0.0
        strategy(p, maps, 0.5 * (v + v_next) / r, force_asked * r, state, dt_s, u, point, cells)
        delivered = point[c_wheel - point_at] / r >= force_asked - 1e-9 * (1.0 + abs(force_asked))
        return delivered, force_asked, f_roll, f_aero, f_grade, theta, grade_cell

    @inlined
    def piece(p, maps, v, aim, distance, dt_s, state, row, cells, grade_distance_m, grade, grade_cell):
        """Drive from ``v`` towards ``aim`` for ``dt_s``; the piece's signals go into ``row``.
        Returns (the speed reached, the grade cell).

        The powertrain is asked for ``aim``; where it falls behind, for the fastest next speed
        it can deliver, found by bisection between a stop (deliverable unless a hill holds the
        car back: the brakes take any excess) and the aim, and the piece is then the one
        evaluated there, exactly. One call site asks: the strategy, inlined into it, is
        compiled once."""
        mass, g, r = p[0], p[1], p[6]
        m_eff = vehicle_effective_mass(p)
        point, u = row[point_at:point_end], row[control_at:control_end]
        trial, low, high, binding = aim, 0.0, aim, 0.0
        bisections, searching = 0, True
        while True:
            delivered, force_asked, f_roll, f_aero, f_grade, theta, grade_cell = attempt(
                p, maps, v, trial, distance, dt_s, state, u, point, cells, grade_distance_m, grade, grade_cell)
            if not searching:  # the fastest speed found, evaluated again
                point[c_limit - point_at] = binding
                break
            if bisections == 0:  # the aim itself
                if delivered or (v <= 0.0 and aim <= 0.0):
                    break
                binding = point[c_limit - point_at]
            elif delivered:
                low = trial
            else:
                high, binding = trial, point[c_limit - point_at]
            if bisections > 0 and (high - low <= SPEED_TOLERANCE_MPS * (1.0 + v) or bisections == MAX_BISECTIONS):
                trial, searching = low, False
            else:
                trial, bisections = 0.5 * (low + high), bisections + 1
        force_pt = point[c_wheel - point_at] / r
        if v <= 0.0 and aim <= 0.0:  # parked: the brakes hold the car, no force does work
            v_next = accel = 0.0
            # |M·g·sin θ − F_pt|, N: the brakes hold against the grade whichever way it pulls (facing
            # downhill the force had read 0 N, where the Insight on a 15 % descent needs 1,455 N)
            friction = abs(vehicle.grade_force(mass, g, theta) - force_pt)
        else:
            friction = brakes.friction_force(force_asked, force_pt)
            if delivered:
                accel = (force_pt - friction - f_roll - f_aero - f_grade) / m_eff
                v_next = v + accel * dt_s
                if v_next <= STANDSTILL_MPS:  # at rest, not creeping at 1e-20 m/s (which is not parked)
                    v_next, accel = 0.0, -v / dt_s
            else:
                # Cannot even stop within the piece's forces (a hill too steep): it comes to rest,
                # and the road load, which acts only while the car moves, acts for part of it.
                v_next, accel = 0.0, -v / dt_s
                excess = m_eff * accel - (force_pt - f_roll - f_aero - f_grade)
                road = f_roll + f_aero + f_grade
                share = max(1.0 - excess / road, 0.0) if road > 0.0 else 1.0
                f_roll, f_aero, f_grade = f_roll * share, f_aero * share, f_grade * share
        v_mid = 0.5 * (v + v_next)
        row[c_speed] = v
        row[c_accel] = accel
        row[c_grade] = theta
        row[c_asked] = force_asked * r
        row[c_fric_n] = friction
        row[c_fric] = friction * v_mid
        row[c_roll] = f_roll * v_mid
        row[c_aero] = f_aero * v_mid
        row[c_grade_w] = f_grade * v_mid
        row[c_kinetic] = m_eff * accel * v_mid
        terminal_w = row[c_terminal]
        row[c_out] = max(terminal_w, 0.0)
        row[c_in] = max(-terminal_w, 0.0)
        # braking's share of the charge: no more than the powertrain takes from the wheels (an engine
        # charging through a generator while the car brakes gives the rest)
        row[c_in_braking] = min(row[c_in], max(-force_pt * v_mid, 0.0)) if force_asked < 0.0 else 0.0
        return v_next, grade_cell

    @compiled
    def account(totals, row, dt_s):
        """Add one piece's energies, times, charge and extremes to the run totals."""
        for i, c in enumerate(flow_columns):
            totals[i] += row[c] * dt_s
        mode = int(row[c_mode])
        wheel_w = row[c_kinetic] + row[c_roll] + row[c_aero] + row[c_grade_w]  # = (F_pt − F_friction)·v_mid
        if wheel_w > 0.0:
            totals[wheel_positive_at + mode] += wheel_w * dt_s
        else:
            totals[wheel_braking_at + mode] -= wheel_w * dt_s
        totals[mode_at + mode] += dt_s
        totals[limit_at + int(row[c_limit])] += dt_s
        if has_current:
            charge_ah = row[c_current] * dt_s / 3600.0
            if charge_ah > 0.0:
                totals[t_out_ah] += charge_ah
            else:
                totals[t_in_ah] -= charge_ah
        if has_gear:  # (numba does not check bounds: a gear beyond the last slot counts in it)
            totals[gear_at + min(max(int(row[c_gear]), 0), last_gear)] += dt_s

    @inlined
    def drive(p, maps, speed_desired_mps, grade_distance_m, grade, band_low_mps, band_high_mps, dt_s, state,
              totals, trace, sub, cells, record):
        """Drive the cycle sampled every ``dt_s``; ``state`` holds the initial state and is left
        at the final one; ``totals`` is filled; if ``record``, ``trace`` gets a row per step
        (flows as the step's means, the rest from its longest piece, or from the last piece that
        records the declaration's event, so that a row shows the gear the step ends in and why
        it changed); else it is not touched. ``sub`` is each piece's working row, followed by a
        spare one for ``crossing`` (``Layout.n_scratch``). Nothing is allocated."""
        spare = sub[n_columns:]
        spare_point, spare_u = spare[point_at:point_end], spare[control_at:control_end]
        saved = spare[state_at:state_at + n_state]
        totals[:] = 0.0
        for s in range(n_state):
            totals[state_totals_at + 3 * s] = state[s]
            totals[state_totals_at + 3 * s + 1] = state[s]
        v = speed_desired_mps[0]
        distance = 0.0
        grade_cell = 0

        for k in range(speed_desired_mps.shape[0] - 1):
            # The trace's next speed, less what is left of a gap to it (``gap_left``).
            gap = speed_desired_mps[k] - v
            target = max(speed_desired_mps[k + 1] - gap * gap_left(dt_s), 0.0)
            v_start, distance_start = v, distance
            running_before = state[s_running] if has_running else 0.0
            if record:
                row = trace[k]
                row[:] = 0.0
                longest = 0.0
                evented = False
                for s in range(n_state):
                    row[state_at + s] = state[s]
            remaining = dt_s
            binding = 0.0  # the limit of any piece that fell behind, for the step's trace row
            behind, shortfall = False, 0.0
            for pieces_left in range(max_pieces - 1, -1, -1):
                # The trace is linear within the step: end this piece where a choice changes. A car
                # that fell behind in this step's last piece will not reach the next change in it
                # either: splitting again would only cut ever shorter pieces short of it. The rest
                # of the step then aims at the step's target less what is left of the piece's
                # shortfall (``gap_left``): aiming at the target itself had asked the 15 ms left
                # of a step after an engine-off coast to make up the coast's shortfall at once, and
                # the driver had launched at full throttle, the engine blipped to 4,580 rpm
                # (thesis, WVU suburban, 469 s at 1 s: 2.4 g of the cycle's 340 g).
                h, aim = remaining, max(target - shortfall * gap_left(remaining), 0.0) if behind else target
                share = boundary(p, maps, state, v, target, remaining) if pieces_left > 0 and not behind else np.nan
                if MIN_PIECE_S < remaining * share < remaining - MIN_PIECE_S:  # (not NaN)
                    h, aim = remaining * share, v + (target - v) * share
                for recut in range(MAX_RECUTS + 1):  # one call site: the strategy is inlined once
                    v_next, cell_after = piece(p, maps, v, aim, distance, h, state, sub, cells, grade_distance_m,
                                               grade, grade_cell)
                    # End the piece MIN_PIECE_S past where its own flows make a choice change, so that
                    # the next piece starts past it although the shorter piece's rate differs a little.
                    cut_s = MIN_PIECE_S + crossing(p, maps, state, sub[point_at:point_end], h, v, v_next, aim,
                                                   sub[c_grade], spare_point, spare_u, saved, cells) \
                        if pieces_left > 0 and recut < MAX_RECUTS else np.nan
                    if not cut_s < h - MIN_PIECE_S:  # (NaN: none)
                        break
                    aim, h = v + (aim - v) * (cut_s / h), cut_s
                grade_cell = cell_after
                behind = v_next < aim - SPEED_TOLERANCE_MPS * (1.0 + aim)
                shortfall = aim - v_next
                account(totals, sub, h)
                if sub[c_limit] > 0.0:
                    binding = sub[c_limit]
                if record:
                    for c in flow_columns:
                        row[c] += sub[c] * (h / dt_s)
                    event = event_column >= 0 and sub[event_column] != 0.0
                    if event or (h > longest and not evented):
                        longest, evented = h, evented or event
                        for c in other_columns:
                            row[c] = sub[c]
                advance(p, maps, state, sub[point_at:point_end], h)
                distance += 0.5 * (v + v_next) * h
                v = v_next
                remaining -= h
                if remaining <= 1e-12 * dt_s:
                    break
            if has_running and state[s_running] > 0.5 and running_before <= 0.5:
                totals[t_starts] += 1.0
            for s in range(n_state):
                at = state_totals_at + 3 * s
                totals[at] = min(totals[at], state[s])
                totals[at + 1] = max(totals[at + 1], state[s])
            if record:
                if binding > 0.0:
                    row[c_limit] = binding
                row[c_time] = k * dt_s
                row[c_des] = speed_desired_mps[k]
                row[c_speed] = v_start
                row[c_accel] = (v - v_start) / dt_s
                row[c_dist] = distance_start
            error = speed_desired_mps[k + 1] - v
            totals[t_error_max] = max(totals[t_error_max], abs(error))
            totals[t_error_sq] += error * error * dt_s
            if v < band_low_mps[k + 1] or v > band_high_mps[k + 1]:
                totals[t_outside] += dt_s

        totals[t_distance] = distance
        for s in range(n_state):
            totals[state_totals_at + 3 * s + 2] = state[s]

    @compiled_for_threads
    def run(parameters, maps, speed_desired_mps, grade_distance_m, grade, band_low_mps, band_high_mps, dt_s,
            states, totals, trace, scratch, cells, record):
        """``drive`` for each row of ``parameters``, one vehicle variant a row, into the same rows
        of ``states``, ``totals``, ``scratch`` and ``cells``: one run (traced if ``record``) is a
        matrix of one row, and a batch's threads run their rows through the same compiled code.
        Traced or not is a flag of the run: a traced twin compiled the loop and the strategy
        inlined into it again (9.5 s for the Insight)."""
        for i in range(parameters.shape[0]):
            drive(parameters[i], maps, speed_desired_mps, grade_distance_m, grade, band_low_mps, band_high_mps, dt_s,
                  states[i], totals[i], trace, scratch[i], cells[i], record)

    return run


class Compiled(NamedTuple):
    """The loop of one (topology, strategy): ``run``, for one run (with its trace or without)
    or many variants (without)."""

    run: object


def compile_strategy(declaration: Declaration, strategy, boundary, advance, max_pieces: int = MAX_PIECES,
                     crossing=None) -> Compiled:
    """The loop of one strategy of a topology; numba compiles it on its first call."""
    return Compiled(compile_loop(declaration, strategy, boundary, advance, max_pieces, crossing))


@compiled
def gap_left(dt_s: float) -> float:
    """The share of a gap to the trace that a step of ``dt_s`` leaves: the driver closes it with
    the time constant CATCH_UP_S, dgap/dt = −gap/τ, whose exact step is exp(−dt/τ) at any step
    (closing it at once on a long step would ask a 1 s step for more than a fine one)."""
    return np.exp(-dt_s / CATCH_UP_S)


@compiled
def road_demand(p, v: float, v_next: float, distance: float, dt_s: float, grade_distance_m: np.ndarray,
                grade: np.ndarray, grade_cell: int) -> tuple[float, float, float, float, float, int]:
    """The tractive force, N, that takes the car from ``v`` to ``v_next`` in ``dt_s`` from
    ``distance`` along the road: M_eff·(v₁ − v₀)/dt plus the road load at the mean speed, the
    grade read where the car is at mid-step. Returns (force, rolling, aerodynamic and grade
    forces N, the grade, its cell). The rolling force carries a coast-down's B·v too: tyre and
    bearing losses that grow with speed, dissipated as rolling resistance is."""
    theta, grade_cell = interp1(grade_distance_m, grade, distance + 0.25 * dt_s * (1.5 * v + 0.5 * v_next),
                                grade_cell)
    f_roll, f_aero, f_grade = road_load(p, 0.5 * (v + v_next), theta)
    return vehicle_effective_mass(p) * (v_next - v) / dt_s + f_roll + f_aero + f_grade, f_roll, f_aero, f_grade, \
        theta, grade_cell


@compiled
def road_load(p, speed_mps: float, grade: float) -> tuple[float, float, float]:
    """(rolling, aerodynamic, grade) forces, N, at ``speed_mps`` on ``grade``. The rolling force
    carries the axle's bearing and brake drag too (``vehicle.axle_loss``), dissipated as it is."""
    mass, g, rho, cd, area, crr, b = p[0], p[1], p[2], p[3], p[4], p[5], p[10]
    return (vehicle.rolling_resistance(mass, g, crr, grade) + vehicle.linear_road_load(speed_mps, b)
            + vehicle.axle_loss(mass, p[11], p[12], p[6]),
            vehicle.aerodynamic_drag(speed_mps, rho, cd, area), vehicle.grade_force(mass, g, grade))


@compiled
def vehicle_effective_mass(p) -> float:
    """The car's and its wheels' mass, kg, with a mass factor's constant part (the gear-dependent
    part is the topology's: an inertia on its shaft, crank.inertia_kg_m2)."""
    return vehicle.effective_mass(p[0], 0.0, p[8], 0.0, p[7], 0.0, p[6])


@compiled
def level_road_force(p, speed_mps: float, accel_mps2: float) -> float:
    """The tractive force, N, that accelerates the car at ``accel_mps2`` at ``speed_mps`` on a level road."""
    f_roll, f_aero, _ = road_load(p, speed_mps, 0.0)
    return vehicle_effective_mass(p) * accel_mps2 + f_roll + f_aero


@compiled
def clear(point: np.ndarray) -> None:
    """Zero an operating point: the same row serves every call of an ``evaluate``."""
    for i in range(point.shape[0]):
        point[i] = 0.0


@compiled
def no_boundary(p, maps, state, v: float, v_next: float, dt_s: float) -> float:
    """For a topology whose choices do not jump with speed."""
    return np.nan


@compiled
def no_crossing(p, maps, state, point, dt_s: float, v: float, v_next: float, aim: float, grade: float, spare_point,
                spare_u, saved, cells) -> float:
    """For a topology whose choices ``boundary`` finds before the piece."""
    return np.nan


def grade_by_distance(cycle_distance_m: np.ndarray, grade: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The cycle's grade as a function of the distance along it (a grid and its values), so
    that a car behind the trace meets each hill where it is, not when the trace gets there.
    Stretches where the trace stands still repeat a distance; the first grade there is kept."""
    distance, first = np.unique(cycle_distance_m, return_index=True)
    if distance.size < 2:
        return grid([0.0, 1.0]), np.full(2, grade[0] if grade.size else 0.0)
    return grid(distance), np.ascontiguousarray(grade[first])

