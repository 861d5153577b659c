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
  alone leaves where s₀ is not the car's balancing factor.
- **DP replay**: the price is the dynamic programme's cost to go at the end of the step,
  J_{k+1}(SOC', engine running after) (``dp.py``), the optimal control re-derived at the SOC the
  forward model really reaches: the DP's optimum, replayed through the forward model.

Each candidate is one call of the topology's ``evaluate`` at the loop's own state; if none
delivers what the driver asks, the one that comes nearest is kept (the loop then finds the speed
the car can reach). The strategy reads its prices from ``Guide``, passed where the loop passes
the topology's maps; ``advance`` keeps the guide's clock, which tells the replay its step.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..components import battery
from ..jit import compiled
from ..powertrains.loop import compile_strategy
from .dp import interpolated

# The price of a SOC beyond what the DP can still bring back, g per unit of SOC beyond it: far
# above any fuel (a unit of the Insight's SOC is 0.9 kWh, some 250 g at the engine's best).
BEYOND_REACH_G_PER_SOC = 1e6


class Guide(NamedTuple):
    """What a guided strategy reads, as the loop's ``maps``."""

    vehicle: tuple               # the topology's Maps
    cost_to_go: np.ndarray       # DP: [step boundary, engine running, SOC node], g
    grid: np.ndarray             # [lowest SOC node, SOC step, step s, torque splits]
    gears: np.ndarray            # the driver's gear at every step, 0-based
    equivalence: np.ndarray      # ECMS: [s₀, k_p per unit SOC, SOC target, k_i per unit SOC per s]
    clock: np.ndarray            # [time since the run began, s; ∫(SOC target − SOC) dt, s]


def guide(maps, gears: np.ndarray, dt_s: float, splits: int, *, cost_to_go: np.ndarray | None = None,
          soc_low: float = 0.0, soc_step: float = 1.0,
          equivalence: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)) -> Guide:
    """A ``Guide`` for one run, its clock and integral at zero."""
    table = np.zeros((1, 2, 1)) if cost_to_go is None else cost_to_go
    return Guide(maps, table, np.array([soc_low, soc_step, dt_s, float(splits)]),
                 np.ascontiguousarray(gears, dtype=np.int64), np.array(equivalence, dtype=float), np.zeros(2))


def guided_strategy(topology, price, minimum_times: bool):
    """The strategy that picks, of the topology's candidates, the one that delivers the wheels'
    torque at least ``fuel·dt + price(p, guide, state, point, dt)``, g. With ``minimum_times``
    it keeps, as the car's own strategy does, the engine's minimum on and off times
    (``engine_may_switch``) and where the car's rules let it stop (``may_stop``): a choice made
    step by step would otherwise stop the engine for one step's saving, and pay its restart the
    next or, in the IMA, lose the regeneration of the braking that follows."""
    Pt = topology.DECLARATION.Pt
    wheel_slot, fuel_slot = int(Pt.WHEEL_TORQUE_NM), int(Pt.FUEL_RATE_G_S)
    running_slot = int(topology.DECLARATION.S.ENGINE_RUNNING)
    evaluate, candidate, candidate_count = topology.evaluate, topology.candidate, topology.candidate_count
    may_switch, engine_runs, may_stop = topology.engine_may_switch, topology.engine_runs, stop_rule(topology)

    @compiled
    def strategy(p, g, wheel_speed_rad_s: float, wheel_torque_nm: float, state, dt_s: float, u: np.ndarray,
                 point: np.ndarray, cells: np.ndarray) -> None:
        maps, splits = g.vehicle, int(g.grid[3])
        step = min(int(g.clock[0] / g.grid[2] + 1e-6), g.gears.shape[0] - 1)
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
    """The topology's ``stored_w(p, state, point)``: the power, W, a step puts into a store the
    optimiser does not track (the power split's spinning engine), which a price counts as kept
    in the battery (what comes back later is priced when it does); else ``nothing_stored``."""
    return getattr(topology, "stored_w", nothing_stored)


def ecms_price(topology):
    """s·(chemical energy − energy into an untracked store)/LHV, g, with
    s = s₀ + k_p·e + k_i·∫e dt, e = SOC_target − SOC."""
    P, Pt = topology.DECLARATION.P, topology.DECLARATION.Pt
    chemical_slot, lhv_slot, soc_slot = int(Pt.BATTERY_CHEMICAL_W), int(P.FUEL_LHV_J_PER_G), \
        int(topology.DECLARATION.S.SOC)
    stored_w = untracked_store(topology)

    @compiled
    def price(p, g, state, point, dt_s: float) -> float:
        s0, gain, target, integral_gain = g.equivalence[0], g.equivalence[1], g.equivalence[2], g.equivalence[3]
        battery_w = point[chemical_slot] - stored_w(p, state, point)
        s = s0 + gain * (target - state[soc_slot]) + integral_gain * g.clock[1]
        return s * battery_w * dt_s / p[lhv_slot]

    return price


def dp_price(topology):
    """The DP's cost to go where this step leaves the battery and the engine, g (energy into an
    untracked store counted as charge at the battery's voltage); beyond what the DP can still
    bring back, the nearest SOC it can, plus ``BEYOND_REACH_G_PER_SOC``."""
    P, Pt, S = topology.DECLARATION.P, topology.DECLARATION.Pt, topology.DECLARATION.S
    current_slot, voltage_slot, soc_slot = int(Pt.BATTERY_CURRENT_A), int(Pt.BATTERY_VOLTAGE_V), int(S.SOC)
    capacity_slot, coulombic_slot = int(P.BATTERY_CAPACITY_AH), int(P.BATTERY_COULOMBIC_EFFICIENCY)
    engine_runs, stored_w = topology.engine_runs, untracked_store(topology)

    @compiled
    def price(p, g, state, point, dt_s: float) -> float:
        soc_low, soc_step, step_s = g.grid[0], g.grid[1], g.grid[2]
        last = g.cost_to_go.shape[0] - 1
        k_next = min(int(math.ceil((g.clock[0] + dt_s) / step_s - 1e-6)), last)
        soc = state[soc_slot] + battery.soc_rate(point[current_slot], p[capacity_slot], p[coulombic_slot]) * dt_s
        soc += stored_w(p, state, point) * dt_s / (point[voltage_slot] * 3600.0 * p[capacity_slot])
        row = g.cost_to_go[k_next, 1 if engine_runs(point) else 0]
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
    """The topology's ``boundary`` and ``advance`` on a ``Guide``; ``advance`` also moves its clock
    and the integral of the SOC's distance from the ECMS target."""
    boundary_of, advance_of = topology.boundary, topology.advance
    soc_slot = int(topology.DECLARATION.S.SOC)

    @compiled
    def boundary(p, g, state, v: float, v_next: float, dt_s: float) -> float:
        return boundary_of(p, g.vehicle, state, v, v_next, dt_s)

    @compiled
    def advance(p, g, state, point: np.ndarray, dt_s: float) -> None:
        advance_of(p, g.vehicle, state, point, dt_s)
        g.clock[0] += dt_s
        g.clock[1] += (g.equivalence[2] - state[soc_slot]) * dt_s

    return boundary, advance


_LOOPS: dict = {}


def guided_loops(topology, kind: str):
    """The loops (``loop.Compiled``) of a topology's ``kind`` of guided strategy, "ecms" or "dp",
    compiled on first use."""
    key = (topology.__name__, kind)
    if key not in _LOOPS:
        price = {"ecms": ecms_price, "dp": dp_price}[kind](topology)
        boundary, advance = clocked(topology)
        strategy = guided_strategy(topology, price, minimum_times=kind == "ecms")
        _LOOPS[key] = compile_strategy(topology.DECLARATION, strategy, boundary, advance)
    return _LOOPS[key]
