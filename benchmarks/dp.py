"""The dynamic-programming optimiser (``hevsim.optimal``): its speed, beside the same recursion
in plain NumPy, and how its optimum moves with the grid.

    python benchmarks/dp.py       # --repeats N (default 5), --cycles udds[,nycc,hwfet,us06]

insight2000 at a 1 s step in the gears its own strategy chose, set up as ``optimal.loops_and_maps``
does. Speed: ``optimal.solve`` on UDDS at SOC steps of 0.001 and 21 or 41 machine torques, after
a compiling run, medians; a cell is one (step, engine state, SOC node, candidate) weighed. Beside
NumPy: ``dp.backward`` and ``dp.numpy_backward`` on the same stage tables. Grid: the DP's fuel at
SOC steps 0.004–0.001 × 11–41 torques against the finest, and the default grid's optimum replayed
through the forward model (``simulate(..., strategy="dp")``).

Published anchors: DynaProg's HEV example (Miretti, Misul & Spessa, SoftwareX 14, 2021), SOC steps
of 0.001 × 21 torque splits × 5 gears × 1370 UDDS stages ≈ 43 M evaluations, in at most 1 s on
2 cores once compiled; PSAT/Autonomie studies (Asher et al.): Toyota's rules within 2–4 % of the
DP's fuel on the 2010 Prius.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numba
import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "src"))  # time this checkout, installed or not

import hevsim
from hevsim import optimal
from hevsim.errors import InputError
from hevsim.optimal import dp
from hevsim.powertrains import TOPOLOGIES
from hevsim.simulate import as_cycle, as_vehicle, prepared_cycle, run_parameters, run_whole

VEHICLE, DT_S = "insight2000", 1.0
CYCLES = ("nycc", "udds", "hwfet", "us06")
SPEED_SOC_STEP, SPEED_SPLITS = 0.001, (21, 41)
GRID_SOC_STEPS, GRID_SPLITS = (0.004, 0.002, 0.001), (11, 21, 41)
DYNAPROG_CELLS_M, DYNAPROG_SECONDS = 43, 1.0


def table(header: list[str], rows: list[list]) -> None:
    """Print a markdown table, then a blank line."""
    for cells in (header, ["---"] * len(header), *rows):
        print("| " + " | ".join(str(cell) for cell in cells) + " |")
    print()


def problem(cycle: str) -> tuple:
    """(vehicle, parameters, prepared cycle, the 0-based gears of one traced run of its own strategy)."""
    vehicle = as_vehicle(VEHICLE)
    parameters, prepared = run_parameters(vehicle, None, None, None), prepared_cycle(as_cycle(cycle), DT_S)
    topology = TOPOLOGIES[vehicle.kind]
    _, frame = run_whole(topology.STRATEGIES[vehicle.strategy], topology.DECLARATION, parameters, vehicle.maps,
                         prepared, DT_S, topology.initial_state(parameters, prepared.uniform.speed_mps[0]),
                         np.zeros(topology.CELLS, dtype=np.int64), True)
    return vehicle, parameters, prepared, frame["gear"].to_numpy() - 1


def solve(setup: tuple, soc_step: float, splits: int) -> optimal.Solution:
    """``optimal.solve`` on a ``problem``."""
    vehicle, parameters, prepared, gears = setup
    return optimal.solve(vehicle, parameters, prepared, DT_S, gears, soc_step=soc_step, splits=splits)


def speed(setup: tuple, repeats: int) -> None:
    """Median times of ``optimal.solve`` at each of ``SPEED_SPLITS``, after a compiling run."""
    rows = []
    for splits in SPEED_SPLITS:
        solve(setup, SPEED_SOC_STEP, splits)  # compiles, or loads the cache
        runs = [solve(setup, SPEED_SOC_STEP, splits) for _ in range(repeats)]
        tables_s = statistics.median(s.tables_s for s in runs)
        backward_s = statistics.median(s.backward_s for s in runs)
        total_s = statistics.median(s.tables_s + s.backward_s for s in runs)
        rows.append([splits, f"{runs[0].cells / 1e6:.1f}", f"{runs[0].evaluations:,}", f"{tables_s:.3f}",
                     f"{backward_s:.3f}", f"{total_s:.3f}", f"{runs[0].cells / total_s / 1e6:.0f}",
                     f"{runs[0].fuel_g:.3f}"])
    print(f"DP speed: {VEHICLE} on UDDS at {DT_S:g} s, SOC step {SPEED_SOC_STEP:g}, "
          f"{numba.config.NUMBA_NUM_THREADS} threads, medians of {repeats}")
    table(["splits", "cells, M", "evaluations", "tables s", "backward s", "total s", "M cells/s", "DP fuel g"], rows)
    total_s = float(rows[0][5])
    print(f"a cell: (step, engine state, SOC node, candidate in the driver's gear); ours {rows[0][1]} M at "
          f"{SPEED_SPLITS[0]} splits beside DynaProg's ≈ {DYNAPROG_CELLS_M} M; {total_s:.3f} s, "
          f"≤ {DYNAPROG_SECONDS:g} s: {'met' if total_s <= DYNAPROG_SECONDS else 'MISSED'}\n")


def beside_numpy(setup: tuple, repeats: int) -> None:
    """``dp.backward`` (median of ``repeats`` after a compiling run) and ``dp.numpy_backward``
    (once) on one set of stage tables."""
    problem = optimal.stages(*setup[:3], DT_S, setup[3], soc_step=SPEED_SOC_STEP, splits=SPEED_SPLITS[0])
    arguments, start = problem.recursion(), problem.start_node
    compiled, times = np.empty((problem.fuel_g.shape[0] + 1, 2, problem.battery[0].size)), []
    for _ in range(repeats + 1):
        started = time.perf_counter()
        dp.backward(*arguments, compiled)
        times.append(time.perf_counter() - started)
    started = time.perf_counter()
    plain = dp.numpy_backward(*arguments)
    numpy_s, compiled_s = time.perf_counter() - started, statistics.median(times[1:])
    finite = np.isfinite(compiled)
    largest = np.abs(compiled[finite] - plain[finite]).max()
    print(f"backward induction beside plain NumPy: UDDS, SOC step {SPEED_SOC_STEP:g}, {SPEED_SPLITS[0]} splits")
    table(["backward", "s", "cost to go at the start node, g"],
          [["compiled (dp.backward)", f"{compiled_s:.3f}", f"{compiled[0, 1, start]:.9f}"],
           ["NumPy (dp.numpy_backward)", f"{numpy_s:.3f}", f"{plain[0, 1, start]:.9f}"]])
    print(f"NumPy / compiled: {numpy_s / compiled_s:.1f}x; |difference| at the start node "
          f"{abs(compiled[0, 1, start] - plain[0, 1, start]):.1e} g, at most {largest:.1e} g over every finite "
          f"cell; infinite in the same cells: {(finite == np.isfinite(plain)).all()}\n")


def grid(cycles: list[str]) -> None:
    """The DP's fuel on each grid against the finest, and at the default grid its replay, per cycle."""
    rows, replays, notes = [], [], {}
    for cycle in cycles:
        setup, fuels = problem(cycle), {}
        for soc_step in GRID_SOC_STEPS:
            for splits in GRID_SPLITS:
                try:
                    fuels[soc_step, splits] = solve(setup, soc_step, splits).fuel_g
                except InputError as error:
                    fuels[soc_step, splits], notes[cycle] = None, error
        finest = fuels[GRID_SOC_STEPS[-1], GRID_SPLITS[-1]]
        rows += [[cycle, soc_step, splits, "no optimum" if fuel is None else f"{fuel:.3f}",
                  "-" if None in (fuel, finest) else f"{100 * (fuel / finest - 1):+.3f}"]
                 for (soc_step, splits), fuel in fuels.items()]
        try:
            summary = hevsim.simulate(VEHICLE, cycle, DT_S, strategy="dp", trace=False).summary
            optimum = summary.optimum["dp_fuel_g"]
            replays.append([cycle, f"{optimum:.3f}", f"{summary.fuel_g:.3f}",
                            f"{100 * (summary.fuel_g / optimum - 1):+.3f}", summary.optimum["dp_steps_beyond_the_car"]])
        except InputError as error:
            replays.append([cycle, "no optimum", "-", "-", "-"])
            notes[cycle] = error
    print(f"DP fuel by grid: {VEHICLE} at {DT_S:g} s, change against {GRID_SOC_STEPS[-1]:g} × {GRID_SPLITS[-1]}")
    table(["cycle", "SOC step", "splits", "DP fuel g", "change %"], rows)
    print(f"replayed through the forward model, default grid ({optimal.DP_SOC_STEP:g} × {optimal.DP_SPLITS})")
    table(["cycle", "DP fuel g", "replayed fuel g", "replay − DP %", "steps beyond the car"], replays)
    for cycle, error in notes.items():
        print(f"no optimum on {cycle} (some grid or all): {error}\n")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="timed runs per case (default 5)")
    parser.add_argument("--cycles", default="udds", help=f"for the grid table, of {','.join(CYCLES)} (default udds)")
    args = parser.parse_args()
    cycles = args.cycles.split(",")
    if not set(cycles) <= set(CYCLES):
        parser.error(f"--cycles: each of {', '.join(CYCLES)}, got {args.cycles}")
    udds = problem("udds")
    speed(udds, args.repeats)
    beside_numpy(udds, args.repeats)
    grid(cycles)
    print(f"published: DynaProg's HEV example ≈ {DYNAPROG_CELLS_M} M evaluations (SOC 0.001 × 21 splits × 5 "
          f"gears × 1370 UDDS stages) in ≤ {DYNAPROG_SECONDS:g} s on 2 cores once compiled; PSAT/Autonomie "
          "(Asher et al.): Toyota's rules within 2–4 % of the DP on the 2010 Prius.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
