"""The optimum of the same model: dynamic programming over the whole cycle (``dp.py``) and ECMS
in the forward loop (``guided.py``), both on the topology's own ``evaluate``.

``solve`` runs the DP; ``loops_and_maps`` gives ``simulate`` the compiled loop and the maps of
an optimising strategy: "dp" replays the DP's optimum through the forward model, "ecms" is
adaptive ECMS, "ecms_tuned" ECMS with the one equivalence factor that ends the cycle charge
balanced (found by shooting: the best any ECMS of a constant factor can do).
"""

from __future__ import annotations

import functools
import time
import warnings
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from ..errors import InputError
from ..limits import check_dp_memory
from ..powertrains import TOPOLOGIES
from . import dp
from .guided import Guide, guide, guided_loops, standstill_charge_factor

OPTIMISING_STRATEGIES = ("dp", "ecms", "ecms_tuned")
# The DP's grid: SOC nodes 0.001 apart over the window, 21 machine torques from −max to +max
# (DynaProg's HEV example: Miretti, Misul & Spessa, SoftwareX 14, 2021).
DP_SOC_STEP = 0.001
DP_SPLITS = 21
# Adaptive ECMS: s₀ prices a joule of the battery's chemical energy at the fuel energy it stands
# for. It is the car's own 1/η_peak, the reciprocal of its engine map's best brake efficiency
# (``Vehicle.peak_brake_efficiency``; the Insight's 0.396: s₀ = 2.52): the least fuel a stored
# joule can have cost, a bound below the balancing factor of any cycle, since charge made through
# the machine and the battery costs more. k_p moves s by 1 for 0.05 of SOC away from the target;
# k_i as much again for each ECMS_INTEGRAL_TIME_S that distance lasts, so the offset left where
# s₀ is not the cycle's balancing factor is worked off within a few minutes of driving. s is held
# at or below the car's standstill break-even (``standstill_break_even``), where charging parked
# begins to pay, and the integral does not grow while it is held there.
ECMS_SOC_GAIN = 20.0
ECMS_INTEGRAL_TIME_S = 300.0
# How far from its initial SOC tuned ECMS may end before a run warns that no constant factor
# balances the cycle (on a steady cruise the choice is all or nothing: the Insight ended 0.044
# short at s = 2.5978, 0.19 over at 2.5977).
TUNED_SOC_TOLERANCE = 0.005


class UnbalancedChargeWarning(UserWarning):
    """Tuned ECMS found no constant equivalence factor that ends the cycle where it began."""


@dataclass(frozen=True, eq=False)
class Solution:
    """A DP solved on one cycle: its optimum on its grid model, and what it took."""

    fuel_g: float                  # least fuel to end charge-sustaining, on the DP's grid model
    soc_path: np.ndarray           # the DP's own optimal SOC at every step boundary
    cost_to_go: np.ndarray         # [step boundary, engine state (0: stopped), SOC node], g
    soc_low: float
    soc_step: float
    splits: int
    dt_s: float
    fuel_per_soc_g: float          # −∂J₀/∂SOC₀: fuel the optimum saves per unit of SOC more at the start
    steps_beyond_the_car: int      # steps no control can drive on the trace (the replay falls behind there)
    evaluations: int               # calls of the topology's evaluate
    cells: int                     # (step, engine state, SOC node, candidate) combinations weighed
    tables_s: float                # wall time of the stage tables
    backward_s: float              # wall time of the backward induction


def optimisable(vehicle) -> object:
    """The vehicle's topology, if an optimiser knows its controls."""
    topology = TOPOLOGIES[vehicle.kind]
    if not hasattr(topology, "candidate"):
        kinds = ", ".join(sorted(kind for kind, t in TOPOLOGIES.items() if hasattr(t, "candidate")))
        raise InputError(vehicle.source, "powertrain.kind", f"a hybrid an optimiser can drive ({kinds})",
                         vehicle.kind)
    return topology


# How far inside its window the stage tables' SOC is kept, as a share of the window: a stage is
# costed once, at the initial SOC, and at an edge of the window evaluate's battery limit for that
# SOC forbids every discharge (or charge) of the whole cycle. From SOC 0.2, the floor, the
# Insight's DP had burnt 277.3 g on UDDS, from 0.201 265.8 g; from 0.8 it had found no control.
# The grid's own edges, not the tables', keep the SOC in its window.
TABLES_INSIDE_WINDOW = 0.05


def tables_parameters(parameters: np.ndarray, P) -> np.ndarray:
    """The parameters the stage tables are costed with: the initial SOC at least
    ``TABLES_INSIDE_WINDOW`` of the window inside it."""
    low, high = parameters[P.SOC_LOW], parameters[P.SOC_HIGH]
    margin = TABLES_INSIDE_WINDOW * (high - low)
    inside = parameters.copy()
    inside[P.SOC_INITIAL] = min(max(parameters[P.SOC_INITIAL], low + margin), high - margin)
    return inside


def soc_grid(parameters: np.ndarray, P, soc_step: float) -> tuple[float, int]:
    """(lowest node, node count): the window from its floor in ``soc_step``, the initial SOC on a
    node (the window's ceiling may fall just short of the last)."""
    low, high, start = parameters[P.SOC_LOW], parameters[P.SOC_HIGH], parameters[P.SOC_INITIAL]
    below = int(np.floor((start - low) / soc_step + 1e-9))
    lowest = start - below * soc_step
    return lowest, below + int(np.floor((high - start) / soc_step + 1e-9)) + 1


def battery_nodes(topology, parameters: np.ndarray, maps, soc: np.ndarray) -> tuple[np.ndarray, ...]:
    """Voc, and R discharging and charging, at each SOC node."""
    cells = np.zeros(topology.CELLS, dtype=np.int64)
    return tuple(np.array([topology.battery_state(parameters, maps, s, cells) for s in soc]).T.copy())


# The DP's price of ending short of the initial SOC, or of leaving the window: the pack's energy
# per unit of SOC as fuel burnt at this efficiency, far below any engine's, so that the optimum
# ends charge-sustaining and within the window whenever any control can.
SHORTFALL_EFFICIENCY = 0.01


def shortfall_penalty_g(parameters: np.ndarray, P, open_circuit_v: float) -> float:
    """g per unit of SOC short of the target at the end (``dp.terminal_cost``)."""
    pack_j = parameters[P.BATTERY_CAPACITY_AH] * 3600.0 * open_circuit_v
    return pack_j / (parameters[P.FUEL_LHV_J_PER_G] * SHORTFALL_EFFICIENCY)


class Stages(NamedTuple):
    """A DP's problem: its stage tables, SOC grid and battery, ready for ``dp.backward``."""

    fuel_g: np.ndarray             # [step, engine state before, candidate]; inf: cannot deliver
    terminal_w: np.ndarray
    runs_after: np.ndarray         # the engine state after (``dp.engine_tracking``)
    soc_low: float
    soc_step: float
    battery: tuple                 # Voc, R discharging, R charging at each node; A·h, coulombic efficiency, step s
    soc_target: float
    penalty_g: float               # per unit of SOC short of the target or outside the window
    steps_beyond_the_car: int
    tables_s: float

    def recursion(self) -> tuple:
        """``dp.backward``'s arguments but the cost to go (``dp.numpy_backward``'s, all of them)."""
        return (self.fuel_g, self.terminal_w, self.runs_after, self.soc_low, self.soc_step, *self.battery,
                self.soc_target, self.penalty_g)

    @property
    def start_node(self) -> int:
        return int(round((self.soc_target - self.soc_low) / self.soc_step))


def dp_models(vehicle, parameters: np.ndarray | None = None) -> bool:
    """Whether the DP can model the vehicle's battery: Voc and R against SOC, a charge in A·h
    to count (a constant-efficiency battery has none)."""
    topology = optimisable(vehicle)
    row = vehicle.parameters if parameters is None else parameters
    return bool(row[topology.DECLARATION.P.BATTERY_CAPACITY_AH] > 0.0)


@functools.cache
def stage_tables(topology):
    """The DP's stage tables of a topology (``dp.compile_stage_tables``): their closures made once,
    compiled on first use."""
    return dp.compile_stage_tables(topology)


def stages(vehicle, parameters: np.ndarray, prepared, dt_s: float, gears: np.ndarray, *,
           soc_step: float = DP_SOC_STEP, splits: int = DP_SPLITS, speed_mps: np.ndarray | None = None) -> Stages:
    """The DP's problem on ``prepared`` (a ``simulate.PreparedCycle``) at step ``dt_s``, from the
    SOC in ``parameters``, in the driver's ``gears`` (0-based, a step each), at the speeds of
    its trace or at ``speed_mps`` (m/s at each step's boundary)."""
    topology = optimisable(vehicle)
    P, maps, lay = topology.DECLARATION.P, vehicle.maps, topology.DECLARATION.layout
    if not dp_models(vehicle, parameters):
        raise InputError(vehicle.source, "battery.model", "a battery the DP can model: internal_resistance "
                         "(Voc and R against SOC, its capacity in A·h)", vehicle.spec.battery.model)
    speed = np.ascontiguousarray(prepared.uniform.speed_mps if speed_mps is None else speed_mps)
    n = speed.size - 1
    candidates = int(topology.candidate_count(parameters, maps, splits))
    engines = int(dp.engine_tracking(topology)[0](parameters, maps, splits))
    # per step: the cost to go; the stage tables; a row of working space
    per_step = 8 * (engines * soc_grid(parameters, P, soc_step)[1] + 2 * engines * candidates + lay.n_state
                    + lay.n_controls + lay.n_point + topology.CELLS + 3) + engines * candidates
    check_dp_memory("dynamic programme", f"steps of {dt_s:g} s", n * per_step)
    demand = np.zeros((3, n))
    dp.stage_demand(parameters, speed, prepared.grade_distance_m, prepared.grade, dt_s, *demand)
    inside = tables_parameters(parameters, P)
    fuel_g, terminal_w = np.zeros((n, engines, candidates)), np.zeros((n, engines, candidates))
    runs_after, beyond = np.zeros((n, engines, candidates), dtype=np.int8), np.zeros(n, dtype=np.int8)
    tables = stage_tables(topology)
    started = time.perf_counter()
    tables(inside, maps, *demand, np.ascontiguousarray(gears, dtype=np.int64), dt_s, splits, fuel_g, terminal_w,
           runs_after, beyond, np.zeros((n, lay.n_state)), np.zeros((n, lay.n_controls)), np.zeros((n, lay.n_point)),
           np.zeros((n, topology.CELLS), dtype=np.int64))
    tables_s = time.perf_counter() - started
    soc_low, n_soc = soc_grid(parameters, P, soc_step)
    nodes = battery_nodes(topology, parameters, maps, soc_low + soc_step * np.arange(n_soc))
    battery = (*nodes, parameters[P.BATTERY_CAPACITY_AH], parameters[P.BATTERY_COULOMBIC_EFFICIENCY], dt_s)
    return Stages(fuel_g, terminal_w, runs_after, soc_low, soc_step, battery, parameters[P.SOC_INITIAL],
                  shortfall_penalty_g(parameters, P, nodes[0][0]), int(np.count_nonzero(beyond)), tables_s)


def solve(vehicle, parameters: np.ndarray, prepared, dt_s: float, gears: np.ndarray, *,
          soc_step: float = DP_SOC_STEP, splits: int = DP_SPLITS, speed_mps: np.ndarray | None = None) -> Solution:
    """The DP's optimum (``stages``); ``InputError`` if no control ends the cycle
    charge-sustaining within the SOC window."""
    problem = stages(vehicle, parameters, prepared, dt_s, gears, soc_step=soc_step, splits=splits,
                     speed_mps=speed_mps)
    n, engines, candidates = problem.fuel_g.shape
    n_soc = problem.battery[0].size
    cost_to_go = np.empty((n + 1, engines, n_soc))
    started = time.perf_counter()
    dp.backward(*problem.recursion(), cost_to_go)
    backward_s = time.perf_counter() - started
    soc_path, choices = np.zeros(n + 1), np.zeros(n, dtype=np.int64)
    optimum = dp.planned(problem.fuel_g, problem.terminal_w, problem.runs_after, problem.soc_low, soc_step,
                         problem.soc_target, *problem.battery, problem.penalty_g, cost_to_go, soc_path, choices)
    if not np.isfinite(optimum) or soc_path[-1] < problem.soc_target - soc_step:
        raise InputError(vehicle.source, "battery", f"a battery that can end {prepared.uniform.name} where it "
                         "began: no control does within its SOC window", f"SOC {problem.soc_target:g}")
    price = marginal_fuel_per_soc(cost_to_go[0, 1], problem.start_node, soc_step)
    return Solution(optimum, soc_path, cost_to_go, problem.soc_low, soc_step, splits, dt_s, price,
                    problem.steps_beyond_the_car, engines * n * candidates, engines * n * candidates * n_soc,
                    problem.tables_s,
                    backward_s)


def marginal_fuel_per_soc(cost_to_go: np.ndarray, node: int, soc_step: float) -> float:
    """−dJ/dSOC at ``node`` of a cost-to-go row, g per unit of SOC: the optimum's price of
    stored charge (its co-state), by central difference (one-sided at an edge)."""
    low, high = max(node - 1, 0), min(node + 1, cost_to_go.size - 1)
    return float((cost_to_go[low] - cost_to_go[high]) / ((high - low) * soc_step))


def standstill_break_even(vehicle, parameters: np.ndarray, dt_s: float, splits: int = DP_SPLITS) -> float:
    """The least fuel energy per joule of chemical energy the battery gains by running the engine
    with the car parked, over the candidates an optimiser offers (the power split's and the
    series hybrid's engine on its line through the generator, the IMA's idling engine loaded by
    its machine, declutched): above it, charging at a standstill pays. inf if the car cannot."""
    topology = optimisable(vehicle)
    lay = topology.DECLARATION.layout
    factor = standstill_charge_factor(topology)
    return float(factor(parameters, vehicle.maps, splits, dt_s, np.zeros(lay.n_state), np.zeros(lay.n_controls),
                        np.zeros(lay.n_point), np.zeros(topology.CELLS, dtype=np.int64)))


def loops_and_maps(strategy: str, vehicle, parameters: np.ndarray, prepared, dt_s: float, trial,
                   **options) -> tuple[object, Guide, dict[str, float]]:
    """(the compiled loops, the maps to run them with, what the optimiser found) for an
    optimising ``strategy``. ``trial(loops, maps, trace)`` runs the cycle, returning (its totals,
    its trace or None): the vehicle's own strategy, run once, gives the driver's gears (an
    optimiser chooses the energy's split, not the gear lever), and ``ecms_tuned`` shoots with it."""
    topology = optimisable(vehicle)
    declaration = topology.DECLARATION
    soc_target = parameters[declaration.P.SOC_INITIAL]
    splits = options.get("splits", DP_SPLITS)
    own = trial(topology.STRATEGIES[vehicle.strategy], vehicle.maps, True)[1]
    gears = own["gear"].to_numpy() - 1 if "gear" in own else np.zeros(len(own), dtype=np.int64)  # none to shift
    if strategy == "dp":
        return optimum_replayed(vehicle, parameters, prepared, dt_s, gears, trial, options)
    loops = guided_loops(topology, "ecms")

    def ecms_guide(s0: float, gain: float = 0.0, integral_gain: float = 0.0, ceiling: float = np.inf) -> Guide:
        return guide(vehicle.maps, gears, dt_s, splits, equivalence=(s0, gain, soc_target, integral_gain, ceiling))

    if strategy == "ecms":
        s0 = options.get("equivalence", 1.0 / vehicle.peak_brake_efficiency)
        gain = options.get("soc_gain", ECMS_SOC_GAIN)
        integral_gain = options.get("soc_integral_gain", gain / ECMS_INTEGRAL_TIME_S)
        ceiling = options.get("equivalence_ceiling", standstill_break_even(vehicle, parameters, dt_s, splits))
        return loops, ecms_guide(s0, gain, integral_gain, ceiling), {
            "equivalence_factor": s0, "soc_gain": gain, "soc_integral_gain": integral_gain,
            "equivalence_ceiling": ceiling}
    soc_end = declaration.totals.index("soc_end")

    def soc_error(s: float) -> float:
        return trial(loops, ecms_guide(s), False)[0][soc_end] - soc_target

    s0 = tuned_equivalence(soc_error)
    error = soc_error(s0)
    if abs(error) > TUNED_SOC_TOLERANCE:
        warnings.warn(UnbalancedChargeWarning(
            f"{vehicle.name}: tuned ECMS: no constant equivalence factor ends {prepared.uniform.name} at its "
            f"initial SOC {soc_target:g}; at s = {s0:.5g} it ends {error:+.3f} from it"), stacklevel=2)
    return loops, ecms_guide(s0), {"equivalence_factor": s0, "soc_balance_error": float(error)}


def optimum_replayed(vehicle, parameters: np.ndarray, prepared, dt_s: float, gears: np.ndarray, trial,
                     options: dict) -> tuple[object, Guide, dict[str, float]]:
    """``loops_and_maps`` for the DP. Where the trace is beyond the car, the car falls behind and
    catches up at full power, steps the DP would plan on the trace: it plans again on the speed
    its first replay drove."""
    loops = guided_loops(optimisable(vehicle), "dp")

    def replayed(solution: Solution) -> Guide:
        return guide(vehicle.maps, gears, dt_s, solution.splits, cost_to_go=solution.cost_to_go,
                     soc_low=solution.soc_low, soc_step=solution.soc_step)

    solution = solve(vehicle, parameters, prepared, dt_s, gears, **options)
    if solution.steps_beyond_the_car:
        driven = boundary_speeds(trial(loops, replayed(solution), True)[1], dt_s)
        first, solution = solution, solve(vehicle, parameters, prepared, dt_s, gears, speed_mps=driven, **options)
        solution = replace(solution, steps_beyond_the_car=first.steps_beyond_the_car,  # the work of both plans
                           evaluations=first.evaluations + solution.evaluations, cells=first.cells + solution.cells,
                           tables_s=first.tables_s + solution.tables_s, backward_s=first.backward_s + solution.backward_s)
    return loops, replayed(solution), found(solution)


def boundary_speeds(trace, dt_s: float) -> np.ndarray:
    """A trace's speed at every step boundary, m/s: each row's at its start, and the last row's end."""
    speed = trace["speed_mps"].to_numpy()
    return np.append(speed, speed[-1] + trace["acceleration_mps2"].to_numpy()[-1] * dt_s)


def found(solution: Solution) -> dict[str, float]:
    """What a run's summary says of the DP it replayed (``Summary.optimum``)."""
    return {"dp_fuel_g": solution.fuel_g, "dp_fuel_per_soc_g": solution.fuel_per_soc_g,
            "dp_soc_step": solution.soc_step, "dp_torque_splits": solution.splits,
            "dp_steps_beyond_the_car": solution.steps_beyond_the_car, "dp_evaluations": solution.evaluations,
            "dp_cells": solution.cells, "dp_seconds": solution.tables_s + solution.backward_s}


# Where the equivalence factor is sought: below 1 a stored joule is worth less than the fuel it
# took at any engine efficiency, above 10 the engine would have to run at 10 %.
EQUIVALENCE_RANGE = (1.0, 10.0)
EQUIVALENCE_TOLERANCE = 1e-4


def tuned_equivalence(soc_error) -> float:
    """The constant equivalence factor at which ``soc_error(s)`` (final minus target SOC, which
    rises with s: a dearer battery is spared) is zero, by Brent's method; the nearer end of
    ``EQUIVALENCE_RANGE`` if it has no root there."""
    from scipy.optimize import brentq

    low, high = EQUIVALENCE_RANGE
    error_low, error_high = soc_error(low), soc_error(high)
    if error_low >= 0.0:
        return low
    if error_high <= 0.0:
        return high
    return float(brentq(soc_error, low, high, xtol=EQUIVALENCE_TOLERANCE))
