"""Strategies that choose, at every step of the forward loop, the candidate control of least
cost: the fuel of the step plus a price on what it does to the battery.

- **ECMS** (equivalent consumption minimisation; Paganelli et al., "Equivalent consumption
  minimization strategy for parallel hybrid powertrains", IEEE VTC 2002): the battery's
  chemical power (its losses included, so a charge costs what it really stores) priced at
  ``s`` times the fuel it stands for, P_fuel + s·P_chem. Adaptive ECMS moves ``s`` with the
  SOC's distance from its target and that distance's integral,
  s = s₀ + k_p·e + k_i·∫e dt with e = SOC_target − SOC (Onori, Serrao & Rizzoni, "Hybrid
  Electric Vehicles: Energy Management Strategies", Springer 2016, §5.4), so it sustains charge
  on any cycle without tuning per cycle: the integral removes the offset a proportional term
  alone leaves where s₀ is not the car's balancing factor. ``s`` saturates at the car's
  standstill break-even (``standstill_charge_factor``): above it, charging parked pays at every
  stop, which a charge-sustaining optimum's co-state should not ask for (on US06 the series
  hybrid's does: docs/optimal.md); while it is saturated the integral does not grow
  (conditional integration, the standard anti-windup of a saturated PI controller). The target
  falls with the car's kinetic energy, by the charge its braking will store (Ambühl & Guzzella,
  "Predictive reference signal generator for hybrid electric vehicles", IEEE TVT 58(9), 2009): a
  car at speed holds back the room its next stop fills, and a cycle's last deceleration no
  longer ends it above its start. The share of braking energy stored is the run's own so far (``kinetic_credit``).
- **DP replay**: the price is the dynamic programme's cost to go at the end of the step,
  J_{k+1}(SOC', engine state after) (``dp.py``), the optimal control re-derived at the SOC the
  forward model really reaches: the DP's optimum, replayed through the forward model.

Each candidate is one call of the topology's ``evaluate`` at the loop's own state; if none
delivers what the driver asks, the one that comes nearest is kept (the loop then finds the speed
the car can reach). The strategy reads its prices from ``Guide``, passed where the loop passes
the topology's maps; ``advance`` keeps the guide's clock, which tells the replay its step.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np

from ..components import battery
from ..jit import called, compiled
from ..powertrains.loop import compile_strategy, level_road_force, vehicle_effective_mass
from .dp import engine_tracking, interpolated

# The price of a SOC beyond what the DP can still bring back, g per unit of SOC beyond it: far
# above any fuel (a unit of the Insight's SOC is 0.9 kWh, some 250 g at the engine's best).
BEYOND_REACH_G_PER_SOC = 1e6
# Guide.clock's slots: the run's time, s; ECMS's ∫e dt, s; of the piece the strategy last chose
# for, its wheel speed, rad/s, the wheel torque asked, N·m, and the SOC its kinetic energy stands
# for (``kinetic_credit``); the kinetic energy the car has given up so far while its wheels
# brake, J, and the chemical energy stored in the battery meanwhile, J.
TIME, INTEGRAL, SPEED, ASKED, CREDIT, KINETIC_J, STORED_J = range(7)


class Guide(NamedTuple):
    """What a guided strategy reads, as the loop's ``maps``."""

    vehicle: tuple               # the topology's Maps
    cost_to_go: np.ndarray       # DP: [step boundary, engine state (0: stopped), SOC node], g
    grid: np.ndarray             # [lowest SOC node, SOC step, step s, torque splits]
    gears: np.ndarray            # the driver's gear at every step, 0-based
    equivalence: np.ndarray      # ECMS: [s₀, k_p per unit SOC, SOC target, k_i per unit SOC per s, s's ceiling]
    clock: np.ndarray            # the run's running record, slots TIME … STORED_J


def guide(maps, gears: np.ndarray, dt_s: float, splits: int, *, cost_to_go: np.ndarray | None = None,
          soc_low: float = 0.0, soc_step: float = 1.0,
          equivalence: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, math.inf)) -> Guide:
    """A ``Guide`` for one run, its clock and integral at zero; ``equivalence`` (s₀, k_p, SOC
    target, k_i, s's ceiling), the ceiling infinite if left out."""
    equivalence = (*equivalence, math.inf)[:5]
    table = np.zeros((1, 2, 1)) if cost_to_go is None else cost_to_go
    return Guide(maps, table, np.array([soc_low, soc_step, dt_s, float(splits)]),
                 np.ascontiguousarray(gears, dtype=np.int64), np.array(equivalence, dtype=float), np.zeros(7))


def guided_strategy(topology, price, credit, minimum_times: bool):
    """The strategy that picks, of the topology's candidates, the one that delivers the wheels'
    torque at least ``fuel·dt + price(p, guide, state, point, dt)``, g, first noting in the
    guide's clock the wheels' speed and torque and ``credit(p, guide, wheel speed, state,
    cells)``, the SOC the car's kinetic energy stands for. With ``minimum_times``
    it keeps, as the car's own strategy does, the engine's minimum on and off times
    (``engine_may_switch``) and where the car's rules let it stop (``may_stop``): a choice made
    step by step would otherwise stop the engine for one step's saving, and pay its restart the
    next or, in the IMA, lose the regeneration of the braking that follows."""
    Pt = topology.DECLARATION.Pt
    wheel_slot, fuel_slot = int(Pt.WHEEL_TORQUE_NM), int(Pt.FUEL_RATE_G_S)
    running_slot = int(topology.DECLARATION.S.ENGINE_RUNNING)
    evaluate, candidate, candidate_count = called(topology.evaluate), topology.candidate, topology.candidate_count
    may_switch, engine_runs, may_stop = topology.engine_may_switch, topology.engine_runs, stop_rule(topology)
    soc_slot, stop_floor = int(topology.DECLARATION.S.SOC), getattr(topology, "stop_floor_soc", no_stop_floor)

    @compiled
    def strategy(p, g, wheel_speed_rad_s: float, wheel_torque_nm: float, state, dt_s: float, u: np.ndarray,
                 point: np.ndarray, cells: np.ndarray) -> None:
        maps, splits = g.vehicle, int(g.grid[3])
        g.clock[SPEED], g.clock[ASKED] = wheel_speed_rad_s, wheel_torque_nm
        g.clock[CREDIT] = credit(p, g, wheel_speed_rad_s, state, cells)
        step = min(int(g.clock[TIME] / g.grid[2] + 1e-6), g.gears.shape[0] - 1)
        tolerance = 1e-9 * (1.0 + abs(wheel_torque_nm))
        most, most_gear, most_c = -math.inf, 0, 0
        for gear in range(g.gears[step], -1, -1):  # the driver's gear, or down where it cannot deliver
            best, best_c = math.inf, 0
            for c in range(candidate_count(p, maps, splits)):
                candidate(p, maps, wheel_speed_rad_s, gear, c, splits, u, cells)
                feasible = evaluate(p, maps, wheel_speed_rad_s, wheel_torque_nm, u, state, dt_s, point, cells)
                runs = engine_runs(point)
                if minimum_times and runs != (state[running_slot] > 0.5) and (
                        may_switch(p, state, runs) != runs
                        or not (runs or may_stop(p, maps, wheel_speed_rad_s, wheel_torque_nm, gear))):
                    continue
                if not runs and state[soc_slot] <= stop_floor(p, maps, state[soc_slot], dt_s, cells):
                    continue  # no restart left in the battery: the engine runs, as the car's own rules run it
                delivered = point[wheel_slot]
                if feasible and delivered >= wheel_torque_nm - tolerance:
                    cost = point[fuel_slot] * dt_s + price(p, g, state, point, dt_s)
                    if cost < best:
                        best, best_c = cost, c
                elif delivered > most:
                    most, most_gear, most_c = delivered, gear, c
            if best < math.inf:
                candidate(p, maps, wheel_speed_rad_s, gear, best_c, splits, u, cells)
                evaluate(p, maps, wheel_speed_rad_s, wheel_torque_nm, u, state, dt_s, point, cells)
                return
        candidate(p, maps, wheel_speed_rad_s, most_gear, most_c, splits, u, cells)
        evaluate(p, maps, wheel_speed_rad_s, wheel_torque_nm, u, state, dt_s, point, cells)

    return strategy


@compiled
def no_stop_floor(p, maps, soc: float, dt_s: float, cells: np.ndarray) -> float:
    """A topology that keeps no restart in reserve (its own loop limits what a start draws): −inf."""
    return -math.inf


@compiled
def stops_anywhere(p, maps, wheel_speed_rad_s: float, wheel_torque_nm: float, gear: int) -> bool:
    """A topology whose engine may stop wherever its minimum times allow: True."""
    return True


def stop_rule(topology):
    """The topology's ``may_stop(p, maps, wheel speed, wheel torque, gear)``: where its own rules
    let a running engine stop; else ``stops_anywhere``."""
    return getattr(topology, "may_stop", stops_anywhere)


@compiled
def nothing_stored(p, state, point) -> float:
    """A topology with no store but its battery: 0 W."""
    return 0.0


def untracked_store(topology):
    """The topology's ``stored_w(p, state, point)``: the power, W, a step puts into a store ECMS
    does not track (the power split's spinning engine), which its price counts as kept in the
    battery (what comes back later is priced when it does); else ``nothing_stored``. The DP
    tracks the power split's engine speed in its state (``dp.engine_tracking``)."""
    return getattr(topology, "stored_w", nothing_stored)


# The least ECMS's factor falls to: a stored joule is worth more than nothing, so that drawing the
# battery for no gain (motoring against the friction brakes) is never the cheaper choice. Down a
# long hill, the SOC above its target for minutes, the integral had wound the factor below zero:
# insight2000 assisted through 52 braking steps of a 5 % descent (441 kJ into the brakes), 18.8 %
# above the DP.
EQUIVALENCE_FLOOR = 0.01


@compiled
def equivalence_factor(g, soc: float) -> tuple[float, float]:
    """(s, e): ECMS's factor, s₀ + k_p·e + k_i·∫e dt between ``EQUIVALENCE_FLOOR`` and its
    ceiling, and e = SOC_target − credit − SOC (``kinetic_credit``)."""
    s0, gain, target, integral_gain, ceiling = (g.equivalence[0], g.equivalence[1], g.equivalence[2],
                                                g.equivalence[3], g.equivalence[4])
    e = target - g.clock[CREDIT] - soc
    return min(max(s0 + gain * e + integral_gain * g.clock[INTEGRAL], EQUIVALENCE_FLOOR), ceiling), e


def ecms_price(topology):
    """s·(chemical energy − energy into an untracked store)/LHV, g, s from
    ``equivalence_factor``."""
    P, Pt = topology.DECLARATION.P, topology.DECLARATION.Pt
    chemical_slot, lhv_slot, soc_slot = int(Pt.BATTERY_CHEMICAL_W), int(P.FUEL_LHV_J_PER_G), \
        int(topology.DECLARATION.S.SOC)
    stored_w = untracked_store(topology)

    @compiled
    def price(p, g, state, point, dt_s: float) -> float:
        battery_w = point[chemical_slot] - stored_w(p, state, point)
        return equivalence_factor(g, state[soc_slot])[0] * battery_w * dt_s / p[lhv_slot]

    return price


def kinetic_credit(topology):
    """η̂·½·M_eff·v²/(3600·C·Voc): the SOC that braking the car from ``v`` to rest would store,
    η̂ the share of the kinetic energy given up while braking that the battery has stored so
    far in the run (none before the car first brakes), so that the credit is the car's own on
    this cycle, not a constant of the strategy. ΔSOC per J of chemical energy is
    1/(3600·C·Voc): the cells store I·dt/(3600·C) and P_chem = Voc·I."""
    P, S = topology.DECLARATION.P, topology.DECLARATION.S
    radius_slot, capacity_slot, soc_slot = int(P.WHEEL_RADIUS_M), int(P.BATTERY_CAPACITY_AH), int(S.SOC)
    battery_state = topology.battery_state

    @compiled
    def credit(p, g, wheel_speed_rad_s: float, state, cells: np.ndarray) -> float:
        if g.clock[KINETIC_J] <= 0.0:
            return 0.0
        share = min(max(g.clock[STORED_J] / g.clock[KINETIC_J], 0.0), 1.0)
        speed_mps = wheel_speed_rad_s * p[radius_slot]
        open_circuit_v = battery_state(p, g.vehicle, state[soc_slot], cells)[0]
        kinetic_j = 0.5 * vehicle_effective_mass(p) * speed_mps * speed_mps
        return share * kinetic_j / (3600.0 * p[capacity_slot] * open_circuit_v)

    return credit


@compiled
def no_credit(p, g, wheel_speed_rad_s: float, state, cells: np.ndarray) -> float:
    """For the DP's replay, whose cost to go prices the SOC itself: 0."""
    return 0.0


def dp_price(topology):
    """The DP's cost to go where this step leaves the battery and the engine (its engine state,
    ``dp.engine_tracking``), g (energy into a store the DP does not track counted as charge at
    the battery's voltage); beyond what the DP can still bring back, the nearest SOC it can,
    plus ``BEYOND_REACH_G_PER_SOC``."""
    P, Pt, S = topology.DECLARATION.P, topology.DECLARATION.Pt, topology.DECLARATION.S
    current_slot, voltage_slot, soc_slot = int(Pt.BATTERY_CURRENT_A), int(Pt.BATTERY_VOLTAGE_V), int(S.SOC)
    capacity_slot, coulombic_slot = int(P.BATTERY_CAPACITY_AH), int(P.BATTERY_COULOMBIC_EFFICIENCY)
    engine_state = engine_tracking(topology)[2]
    stored_w = nothing_stored if hasattr(topology, "engine_states") else untracked_store(topology)

    @compiled
    def price(p, g, state, point, dt_s: float) -> float:
        soc_low, soc_step, step_s = g.grid[0], g.grid[1], g.grid[2]
        last = g.cost_to_go.shape[0] - 1
        k_next = min(int(math.ceil((g.clock[TIME] + dt_s) / step_s - 1e-6)), last)
        soc = state[soc_slot] + battery.soc_rate(point[current_slot], p[capacity_slot], p[coulombic_slot]) * dt_s
        soc += stored_w(p, state, point) * dt_s / (point[voltage_slot] * 3600.0 * p[capacity_slot])
        row = g.cost_to_go[k_next, engine_state(p, g.vehicle, point, int(g.grid[3]))]
        x = (soc - soc_low) / soc_step
        value = interpolated(row, x)
        if value < math.inf:
            return value
        return nearest_reachable(row, x)

    return price


@compiled
def nearest_reachable(row: np.ndarray, x: float) -> float:
    """The finite cost to go nearest fractional node ``x``, plus the price of the SOC between;
    inf if there is none."""
    best = math.inf
    for i in range(row.shape[0]):
        if row[i] < math.inf:
            best = min(best, row[i] + BEYOND_REACH_G_PER_SOC * abs(x - i))
    return best


def clocked(topology):
    """The topology's ``boundary`` and ``advance`` on a ``Guide``; ``advance`` also moves its clock,
    the integral of the SOC's distance from the ECMS target (but while ``s`` is at its ceiling or floor
    and that distance would raise it further: conditional integration) and, while the wheels
    brake, the kinetic energy the car gives up, −M_eff·a·v·dt = (−T_w/r + level road load)·v·dt (a grade's
    share is taken as the road's, not the car's motion), and the chemical energy stored meanwhile."""
    boundary_of, advance_of = topology.boundary, topology.advance
    P, S, Pt = topology.DECLARATION.P, topology.DECLARATION.S, topology.DECLARATION.Pt
    soc_slot, chemical_slot, radius_slot = int(S.SOC), int(Pt.BATTERY_CHEMICAL_W), int(P.WHEEL_RADIUS_M)

    @compiled
    def boundary(p, g, state, v: float, v_next: float, dt_s: float) -> float:
        return boundary_of(p, g.vehicle, state, v, v_next, dt_s)

    @compiled
    def advance(p, g, state, point: np.ndarray, dt_s: float) -> None:
        advance_of(p, g.vehicle, state, point, dt_s)
        g.clock[TIME] += dt_s
        s, e = equivalence_factor(g, state[soc_slot])
        if not (s >= g.equivalence[4] and e > 0.0) and not (s <= EQUIVALENCE_FLOOR and e < 0.0):
            g.clock[INTEGRAL] += e * dt_s
        if g.clock[ASKED] < 0.0:
            r, speed_mps = p[radius_slot], g.clock[SPEED] * p[radius_slot]
            g.clock[KINETIC_J] += (level_road_force(p, speed_mps, 0.0) - g.clock[ASKED] / r) * speed_mps * dt_s
            g.clock[STORED_J] -= point[chemical_slot] * dt_s

    return boundary, advance


@functools.cache
def standstill_charge_factor(topology):
    """The break-even factor of charging parked, compiled once per topology: ``factor(p, maps, splits, dt_s, state,
    u, point, cells)``, the least fuel energy per joule of chemical energy the battery gains, of
    the topology's candidates that run the engine with the car at rest and asked for nothing, each
    from the state it runs steadily in (``stage_state``), against the engine stopped:
    fuel·LHV/(P_chem,off − (P_chem − stored_w)), the factor above which ECMS's own choice charges
    at a standstill. inf if no candidate charges parked."""
    Pt = topology.DECLARATION.Pt
    fuel_slot, chemical_slot = int(Pt.FUEL_RATE_G_S), int(Pt.BATTERY_CHEMICAL_W)
    lhv_slot = int(topology.DECLARATION.P.FUEL_LHV_J_PER_G)
    evaluate, candidate, candidate_count = called(topology.evaluate), topology.candidate, topology.candidate_count
    stage_state, engine_runs, stored_w = topology.stage_state, topology.engine_runs, untracked_store(topology)

    @compiled
    def parked(p, maps, c: int, splits: int, running: bool, dt_s: float, state, u, point, cells) -> bool:
        """Candidate ``c`` with the car at rest and asked for nothing, the engine running before
        or not, evaluated into ``point``: whether it delivers."""
        candidate(p, maps, 0.0, 0, c, splits, u, cells)
        stage_state(p, maps, 0.0, 0, running, u, state)
        return evaluate(p, maps, 0.0, 0.0, u, state, dt_s, point, cells)

    @compiled
    def factor(p, maps, splits: int, dt_s: float, state, u, point, cells) -> float:
        n = candidate_count(p, maps, splits)
        stopped_w = math.inf
        for c in range(n):
            if parked(p, maps, c, splits, False, dt_s, state, u, point, cells) and not engine_runs(point):
                stopped_w = point[chemical_slot]
                break
        best = math.inf
        if stopped_w == math.inf:  # the engine cannot be stopped parked: nothing to weigh against
            return best
        for c in range(n):
            if not parked(p, maps, c, splits, True, dt_s, state, u, point, cells) or not engine_runs(point):
                continue
            gained_w = stopped_w - (point[chemical_slot] - stored_w(p, state, point))
            if gained_w > 0.0 and point[fuel_slot] > 0.0:
                best = min(best, point[fuel_slot] * p[lhv_slot] / gained_w)
        return best

    return factor


_LOOPS: dict = {}


def guided_loops(topology, kind: str):
    """The loops (``loop.Compiled``) of a topology's ``kind`` of guided strategy, "ecms" or "dp",
    compiled on first use."""
    key = (topology.__name__, kind)
    if key not in _LOOPS:
        price = {"ecms": ecms_price, "dp": dp_price}[kind](topology)
        credit = kinetic_credit(topology) if kind == "ecms" else no_credit
        boundary, advance = clocked(topology)
        strategy = guided_strategy(topology, price, credit, minimum_times=kind == "ecms")
        _LOOPS[key] = compile_strategy(topology.DECLARATION, strategy, boundary, advance)
    return _LOOPS[key]
