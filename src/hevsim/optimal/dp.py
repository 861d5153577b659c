"""Dynamic programming: the least fuel over a whole cycle, by backward induction (Bellman).

The state is (SOC, engine state): whether the engine runs, or for a topology that carries more
of it from step to step, as the power split carries its engine's speed, which of its states it
is in (``engine_tracking``; 0 is the engine stopped). The stage is one step of the trace; the
control is one of the topology's candidates (``candidate``: for the IMA hybrid every gear ×
machine torque with the engine on, and the engine off). The trace gives each step's wheel speed
and torque (the driver on the trace, ``loop.road_demand``), so the stage costs are known in
advance:

1. ``stage_tables``: each (step, engine state before, candidate) is one call of the
   topology's ``evaluate``, from the state the step starts in (``engine_tracking``'s
   ``tracked_state``): the fuel it burns, g, the battery terminal power it asks, W, the engine
   state after, and whether it delivers the wheels' torque at all (infeasible: fuel = inf).
   The engine state before matters: a restart's cranking is drawn from the battery, and the
   power split's engine spins up or down from the speed it turned at. The terminal power kept
   is the steady one that gives the cells the charge ``evaluate``'s step gives them
   (``steady_terminal_w``): a start's draw is priced over the engine's run-up, not the step.
2. ``backward``: J_N(SOC) = 0 where SOC ≥ the initial SOC (charge-sustaining), a penalty far
   above any fuel's price per unit of SOC short of it below (``terminal_cost``);
   J_k(SOC, e) = min over candidates of fuel + J_{k+1}(SOC', e'), with SOC' from the battery's
   own model at this SOC (Voc(SOC), R(SOC), coulombic efficiency, ``battery.current``), a
   step that would leave the window below priced at the same penalty per unit of SOC it would
   leave it by (``future_cost``), and one that would leave it above ending at its top: a full
   battery takes no more, and the forward model's brakes take the rest of the braking (priced
   as a penalty, a long descent's regeneration had made the DP burn fuel to spin the engine with
   it: 18 g where the car's own rules burnt none).
   J_{k+1} is interpolated linearly in SOC between grid nodes, and is infinite if either node
   is: an infeasible region never leaks a finite cost into its neighbour (Sundström, Ambühl &
   Guzzella, "On implementation of dynamic programming for optimal control problems with final
   state constraints", Oil & Gas Sci. Tech. 65, 2010, on the leak of nearest-neighbour and
   penalty schemes).

The battery is the only part whose response depends on SOC, so each (step, candidate) is
evaluated once and its battery worked out at every SOC node: the cost of a cell is one square
root and one interpolation. The battery's power limits are ``evaluate``'s, at the initial SOC
(over the Insight's window they move by ±12 %); the replay through the forward model applies
them at the SOC it is at. ``numpy_backward`` is the same recursion written as a user would in
NumPy, for the benchmark and the tests.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numba import prange

from ..components import battery
from ..jit import called, compiled, compiled_parallel
from ..powertrains.loop import road_demand

NO_CANDIDATE = -1


@compiled
def interpolated(row: np.ndarray, x: float) -> float:
    """``row`` (values at nodes 0, 1, …) at fractional node ``x`` within them, linearly; inf if
    either neighbour is (no leak out of an infeasible region)."""
    last = row.shape[0] - 1
    j = min(max(int(x), 0), max(last - 1, 0))
    t = min(max(x - j, 0.0), 1.0)
    if last == 0 or t == 0.0:
        return row[j]
    if t == 1.0:
        return row[j + 1]
    a, b = row[j], row[j + 1]
    if a == math.inf or b == math.inf:
        return math.inf
    return a + t * (b - a)


@compiled
def future_cost(row: np.ndarray, x: float, soc_step: float, penalty_g: float) -> float:
    """The cost to go at fractional node ``x`` (at most the last node: ``best_choice`` ends a
    step past the window's top there): ``interpolated`` within the window, and below it the
    floor's value plus ``penalty_g`` per unit of SOC short. A hard floor (inf below) would leak
    inwards: interpolating next to an infeasible node is infeasible, so the infeasible band
    would grow by a node every step however short the step, until it filled the window."""
    if x < 0.0:
        return row[0] + penalty_g * -x * soc_step
    return interpolated(row, x)


@compiled
def next_soc(soc: float, terminal_w: float, open_circuit_v: float, r_discharge: float, r_charge: float,
             capacity_ah: float, coulombic_efficiency: float, dt_s: float) -> float:
    """SOC after ``dt_s`` at this terminal power (W, discharging > 0): the Rint current, the
    charge stored with the coulombic efficiency (``battery.soc_rate``)."""
    current = battery.current(terminal_w, open_circuit_v, r_discharge if terminal_w > 0.0 else r_charge)
    return soc + battery.soc_rate(current, capacity_ah, coulombic_efficiency) * dt_s


@compiled
def best_choice(k: int, i: int, soc: float, engine: int, fuel_g, terminal_w, runs_after, soc_low: float,
                soc_step: float, open_circuit_v, r_discharge, r_charge, 
                capacity_ah: float, coulombic_efficiency: float, dt_s: float, penalty_g: float,
                cost_to_go) -> tuple[float, int, float]:
    """(least cost to go, g; its candidate; the SOC it leads to) from node ``i`` (at ``soc``)
    of step ``k`` in engine state ``engine`` (0: stopped) before it. A step past the window's top ends
    there: a full battery stores no more."""
    best, choice, soc_best = math.inf, NO_CANDIDATE, soc
    soc_top = soc_low + (cost_to_go.shape[2] - 1) * soc_step
    for c in range(fuel_g.shape[2]):
        fuel = fuel_g[k, engine, c]
        if fuel == math.inf:
            continue
        power = terminal_w[k, engine, c]
        soc_next = min(next_soc(soc, power, open_circuit_v[i], r_discharge[i], r_charge[i], capacity_ah,
                                coulombic_efficiency, dt_s), soc_top)
        cost = fuel + future_cost(cost_to_go[k + 1, runs_after[k, engine, c]], (soc_next - soc_low) / soc_step,
                                  soc_step, penalty_g)
        if cost < best:
            best, choice, soc_best = cost, c, soc_next
    return best, choice, soc_best


@compiled
def terminal_cost(cost_to_go, soc_low: float, soc_step: float, soc_target: float, penalty_g: float) -> None:
    """J_N: nothing left to pay at or above ``soc_target``, ``penalty_g`` per unit of SOC short
    of it below. Linear in SOC on either side of a node, so the interpolation is exact and
    nothing leaks; a hard constraint (inf below) would not do: with steps too short to cross a
    node, no node below the target could ever reach it."""
    last = cost_to_go.shape[0] - 1
    for i in range(cost_to_go.shape[2]):
        value = penalty_g * max(soc_target - (soc_low + i * soc_step), 0.0)
        for engine in range(cost_to_go.shape[1]):
            cost_to_go[last, engine, i] = value


@compiled_parallel
def backward(fuel_g, terminal_w, runs_after, soc_low: float, soc_step: float, open_circuit_v, r_discharge,
             r_charge, capacity_ah: float, coulombic_efficiency: float, dt_s: float,
             soc_target: float, penalty_g: float, cost_to_go) -> None:
    """Fill ``cost_to_go[step, engine state, SOC node]`` (g) by backward induction over the stage
    tables ``fuel_g``, ``terminal_w``, ``runs_after`` [step, engine state before, candidate]; the
    battery's Voc, R and power limits are given at each SOC node."""
    terminal_cost(cost_to_go, soc_low, soc_step, soc_target, penalty_g)
    n_soc = cost_to_go.shape[2]
    for k in range(fuel_g.shape[0] - 1, -1, -1):
        for i in prange(n_soc):
            soc = soc_low + i * soc_step
            for engine in range(fuel_g.shape[1]):
                cost_to_go[k, engine, i] = best_choice(
                    k, i, soc, engine, fuel_g, terminal_w, runs_after, soc_low, soc_step, open_circuit_v,
                    r_discharge, r_charge, capacity_ah, coulombic_efficiency, dt_s,
                    penalty_g, cost_to_go)[0]


def numpy_backward(fuel_g, terminal_w, runs_after, soc_low, soc_step, open_circuit_v, r_discharge, r_charge,
                   capacity_ah, coulombic_efficiency, dt_s, soc_target, penalty_g):
    """``backward`` as vectorised NumPy (SOC nodes × candidates at once, per step and engine
    state): what a user writes without a compiler, for the benchmark and the tests."""
    n_steps, _, n_candidates = fuel_g.shape
    n_soc = open_circuit_v.size
    soc = soc_low + soc_step * np.arange(n_soc)
    cost_to_go = np.empty((n_steps + 1, 2, n_soc))
    cost_to_go[-1] = penalty_g * np.maximum(soc_target - soc, 0.0)
    voc, capacity = open_circuit_v[:, None], 3600.0 * capacity_ah
    for k in range(n_steps - 1, -1, -1):
        for engine in range(fuel_g.shape[1]):
            power = terminal_w[k, engine][None, :]
            resistance = np.where(power > 0.0, r_discharge[:, None], r_charge[:, None])
            current = 2.0 * power / (voc + np.sqrt(np.maximum(voc**2 - 4.0 * resistance * power, 0.0)))
            stored = np.where(current > 0.0, current, coulombic_efficiency * current)
            x = np.minimum((soc[:, None] - stored * dt_s / capacity - soc_low) / soc_step, n_soc - 1)  # full: no more
            j = np.clip(x.astype(np.int64), 0, max(n_soc - 2, 0))
            t = np.clip(x - j, 0.0, 1.0)
            rows = cost_to_go[k + 1][runs_after[k, engine]]  # [candidate, SOC]
            a = np.take_along_axis(rows, j.T, axis=1).T
            b = np.take_along_axis(rows, np.minimum(j + 1, n_soc - 1).T, axis=1).T
            with np.errstate(invalid="ignore"):
                future = np.where(t == 0.0, a, np.where(t == 1.0, b, a + t * (b - a)))
            future[np.isinf(a) & (t < 1.0) | np.isinf(b) & (t > 0.0)] = np.inf
            below = x < 0.0
            future[below] = (rows[:, 0][None, :] + penalty_g * -x * soc_step)[below]
            cost = fuel_g[k, engine][None, :] + future
            cost_to_go[k, engine] = cost.min(axis=1)
    return cost_to_go


@compiled
def planned(fuel_g, terminal_w, runs_after, soc_low: float, soc_step: float, soc_initial: float, open_circuit_v,
            r_discharge, r_charge, capacity_ah: float, coulombic_efficiency: float,
            dt_s: float, penalty_g: float, cost_to_go, soc_path, choices) -> float:
    """The DP's own optimal path on its grid model, from ``soc_initial`` in engine state 1 (the
    engine running, at the lowest speed a topology tracks): SOC at every step boundary into
    ``soc_path``, each step's candidate into ``choices`` (``NO_CANDIDATE`` once no finite cost
    is left); returns its fuel, g. Between nodes the battery's values are those of the nearest
    node (``backward`` has them only at nodes)."""
    soc, engine, fuel = soc_initial, 1, 0.0
    soc_path[0] = soc
    n_soc = cost_to_go.shape[2]
    for k in range(fuel_g.shape[0]):
        i = min(max(int(round((soc - soc_low) / soc_step)), 0), n_soc - 1)
        cost, c, soc_next = best_choice(k, i, soc, engine, fuel_g, terminal_w, runs_after, soc_low, soc_step,
                                        open_circuit_v, r_discharge, r_charge, 
                                        capacity_ah, coulombic_efficiency, dt_s, penalty_g, cost_to_go)
        choices[k] = c
        if c == NO_CANDIDATE:
            for rest in range(k + 1, soc_path.shape[0]):
                soc_path[rest] = np.nan
            return math.inf
        fuel += fuel_g[k, engine, c]
        soc, engine = soc_next, runs_after[k, engine, c]
        soc_path[k + 1] = soc
    return fuel


@compiled
def stage_demand(p, speed_mps, grade_distance_m, grade, dt_s: float, wheel_start_rad_s, wheel_speed_rad_s,
                 wheel_torque_nm) -> None:
    """Each step's demand with the car on the trace, as the forward loop asks it
    (``loop.road_demand``): the wheels' speed at the step's start and middle, rad/s, and the
    torque asked of them, N·m (none while parked)."""
    r = p[6]
    distance, cell = 0.0, 0
    for k in range(speed_mps.shape[0] - 1):
        v, v_next = speed_mps[k], speed_mps[k + 1]
        wheel_start_rad_s[k] = v / r
        wheel_speed_rad_s[k] = 0.5 * (v + v_next) / r
        if v <= 0.0 and v_next <= 0.0:
            wheel_torque_nm[k] = 0.0
        else:
            force, _, _, _, _, cell = road_demand(p, v, v_next, distance, dt_s, grade_distance_m, grade, cell)
            wheel_torque_nm[k] = force * r
        distance += 0.5 * (v + v_next) * dt_s


@compiled
def two_engine_states(p, maps, splits: int) -> int:
    """A topology whose DP tracks only whether the engine runs: 2 (0 stopped, 1 running)."""
    return 2


@functools.cache
def engine_tracking(topology):
    """The topology's engine states for the DP: (``engine_states(p, maps, splits)``, their count;
    ``tracked_state(p, maps, wheel_start_rad_s, previous_gear, e, splits, u, state)``, the state a
    step starts from in engine state ``e``; ``engine_state(p, maps, point, splits)``, the engine
    state a point's step ends in). State 0 is the engine stopped, every other one it running. A
    topology whose engine's speed is a choice the forward model carries from step to step (the
    power split's) gives its own; else two states, from its ``stage_state`` and ``engine_runs``."""
    if hasattr(topology, "engine_states"):
        return topology.engine_states, topology.tracked_stage_state, topology.engine_state
    stage_state, engine_runs = topology.stage_state, topology.engine_runs

    @compiled
    def tracked_state(p, maps, wheel_start_rad_s: float, previous_gear: int, e: int, splits: int, u, state) -> None:
        stage_state(p, maps, wheel_start_rad_s, previous_gear, e == 1, u, state)

    @compiled
    def engine_state(p, maps, point, splits: int) -> int:
        return 1 if engine_runs(point) else 0

    return two_engine_states, tracked_state, engine_state


def compile_stage_tables(topology):
    """The stage tables' builder for one topology (its ``evaluate``, ``candidate``,
    ``stage_state`` and ``engine_runs``), compiled on first use, the steps shared among threads.

    ``tables(p, maps, wheel_start_rad_s, wheel_speed_rad_s, wheel_torque_nm, gears, dt_s,
    splits, fuel_g, terminal_w, runs_after, beyond, states, us, points, cells)``: each step's
    demand (the wheels' speed at its start and middle, the torque asked of them) and the
    driver's gear (0-based; a lower one where no candidate in it delivers) in, the tables out.
    Where no candidate of an engine state in any gear delivers, only those that give the wheels
    the most it can are costed, at what they deliver, as the replay's strategy picks (the car
    falls behind there); where neither state can, the step is beyond the car (``beyond[k]`` is
    1). ``states``, ``us``, ``points`` and ``cells`` are a row of working space per step."""
    P, Pt = topology.DECLARATION.P, topology.DECLARATION.Pt
    wheel_slot, fuel_slot = int(Pt.WHEEL_TORQUE_NM), int(Pt.FUEL_RATE_G_S)
    soc_slot, coulombic_slot = int(P.SOC_INITIAL), int(P.BATTERY_COULOMBIC_EFFICIENCY)
    evaluate, candidate = called(topology.evaluate), topology.candidate
    tracked_state, engine_state = engine_tracking(topology)[1:]
    stored_current, battery_state = topology.stored_current, topology.battery_state

    @compiled
    def steady_terminal_w(p, maps, point, cell) -> float:
        """The terminal power that, drawn steadily over the step from the SOC the stage starts
        at, gives the cells the charge this point's step gives them, W: its terminal power but
        for an event (a start's cranking), whose loss ``evaluate`` prices over the event's own
        time, not the step's. The DP works out that power's battery at every SOC."""
        voc, r_discharge, r_charge = battery_state(p, maps, p[soc_slot], cell)
        current = battery.terminal_current(stored_current(p, point), p[coulombic_slot])
        return voc * current - (r_discharge if current > 0.0 else r_charge) * current * current

    @compiled
    def fill(p, maps, k, running, gear, wheel_start_rad_s, wheel_speed_rad_s, asked, previous_gear, dt_s, splits,
             fuel_g, terminal_w, runs_after, state, u, point, cell, least_nm, falling_behind) -> tuple[bool, float]:
        """One (step, engine state)'s candidates in ``gear``, each costed if it gives the wheels
        at least ``least_nm`` at a feasible point (or, ``falling_behind``, at any), else inf;
        returns (whether any is costed, the most torque any gives the wheels)."""
        any_counts, most = False, -math.inf
        for c in range(fuel_g.shape[2]):
            candidate(p, maps, wheel_speed_rad_s, gear, c, splits, u, cell)
            tracked_state(p, maps, wheel_start_rad_s, previous_gear, running, splits, u, state)
            feasible = evaluate(p, maps, wheel_speed_rad_s, asked, u, state, dt_s, point, cell)
            delivered = point[wheel_slot]
            most = max(most, delivered)
            counts = delivered >= least_nm and (feasible or falling_behind)
            any_counts = any_counts or counts
            fuel_g[k, running, c] = point[fuel_slot] * dt_s if counts else math.inf
            terminal_w[k, running, c] = steady_terminal_w(p, maps, point, cell)
            runs_after[k, running, c] = engine_state(p, maps, point, splits)
        return any_counts, most

    @compiled
    def fill_state(p, maps, k, running, gears, wheel_start_rad_s, wheel_speed_rad_s, asked, previous_gear, dt_s,
                   splits, fuel_g, terminal_w, runs_after, state, u, point, cell) -> tuple[bool, float, int]:
        """One (step, engine state)'s candidates in the driver's gear, or down where none there
        delivers the torque asked: (whether any does, the most any gives the wheels, in which gear)."""
        least_nm = asked - 1e-9 * (1.0 + abs(asked))
        most, most_gear = -math.inf, gears[k]
        for gear in range(gears[k], -1, -1):
            delivered, reached = fill(p, maps, k, running, gear, wheel_start_rad_s, wheel_speed_rad_s, asked,
                                      previous_gear, dt_s, splits, fuel_g, terminal_w, runs_after, state, u, point,
                                      cell, least_nm, False)
            if delivered:
                return True, reached, gear
            if reached > most:
                most, most_gear = reached, gear
        return False, most, most_gear

    @compiled_parallel
    def tables(p, maps, wheel_start_rad_s, wheel_speed_rad_s, wheel_torque_nm, gears, dt_s, splits, fuel_g,
               terminal_w, runs_after, beyond, states, us, points, cells):
        for k in prange(wheel_speed_rad_s.shape[0]):
            state, u, point, cell = states[k], us[k], points[k], cells[k]
            previous_gear = gears[k - 1] + 1 if k > 0 else 0
            asked = wheel_torque_nm[k]
            any_delivers = False
            for engine in range(fuel_g.shape[1]):
                delivered, reached, gear = fill_state(p, maps, k, engine, gears, wheel_start_rad_s[k],
                                                      wheel_speed_rad_s[k], asked, previous_gear, dt_s, splits,
                                                      fuel_g, terminal_w, runs_after, state, u, point, cell)
                any_delivers = any_delivers or delivered
                if not delivered:  # only the most this engine state can do, as the replay's strategy does it
                    fill(p, maps, k, engine, gear, wheel_start_rad_s[k], wheel_speed_rad_s[k], asked, previous_gear,
                         dt_s, splits, fuel_g, terminal_w, runs_after, state, u, point, cell,
                         reached - 1e-9 * (1.0 + abs(reached)), True)
            beyond[k] = not any_delivers

    return tables
