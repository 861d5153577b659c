"""hevsim against NREL's FASTSim, single runs and a batch, and hevsim's start-up times.

    pip install '.[bench]'        # hevsim with fastsim==3.1.0
    python benchmarks/run.py      # --repeats N (default 25), --skip-compile (no fresh-cache compile)

Single runs: hevsim (``simulate(..., trace=False)``, end to end, the vehicle and cycle handed over
as objects; and once by name) for the hybrid insight2000, the conventional
advisor_small_conventional and fusion2012, the BEV leaf2016, the series hybrid
advisor_small_series, the power split prius_jpn and the plug-in volt2016; FASTSim 3.1.0's Toyota Prius
(hybrid), Ford Fusion (conventional) and Nissan Leaf 30 kWh (BEV) (``SimDrive.run_once()``, the
simulation built beforehand, history off); on UDDS and HWFET at a 1 s step (hevsim's default), hevsim
at 0.1 s too. hevsim's loops compiled first in worker processes (``compile_ahead``), then all in
this process, one warm-up run each; then, repeat after repeat, each case in turn runs
``BACK_TO_BACK`` times in a row: the first run of a turn is timed "after the others" (the CPU's
caches and predictors filled by the cases before it; a FASTSim run's simulation is built just
before it, untimed, which brings its data back into the caches), the last "back to back" (as a sweep's runs
follow one another, and as timeit times); medians of each. The floors are read back to back, the
same for both tools. Batch: 10,000 insight2000 variants on UDDS at 1 s in a fresh process, its
wall time, its throughput in vehicle-steps per second and the process's peak memory; then 1,000
variants of each hybrid, in this process, for each kind's cost per vehicle-step. Start-up: a
fresh ``hevsim run`` with numba's cache warm, and the first calls' compile times with a cold cache.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "src"))  # time this checkout, installed or not

import hevsim
from hevsim.compile_ahead import compile_ahead, groups_by_topology

SIMPLER_KINDS = ("advisor_small_conventional", "fusion2012", "leaf2016")  # at least as fast as the IMA hybrid
OTHER_HYBRIDS = ("advisor_small_series", "prius_jpn", "volt2016")          # within 2x of its per-step cost
HEVSIM_VEHICLES = ("insight2000", *SIMPLER_KINDS, *OTHER_HYBRIDS)
FASTSIM_VEHICLES = {"Prius": "2016_TOYOTA_Prius_Two.yaml", "Fusion": "2012_Ford_Fusion.yaml",
                    "Leaf": "2016 Nissan Leaf 30 kWh thrml.yaml"}
PEERS = {"Fusion": "fusion2012", "Leaf": "leaf2016"}  # the same record in both tools
BATCH_OVERRIDES = {  # a 10 x 10 x 10 x 10 full factorial
    "chassis.mass_kg": np.linspace(900.0, 1400.0, 10).tolist(),
    "battery.capacity_ah": np.linspace(4.0, 10.0, 10).tolist(),
    "transmission.final_drive_ratio": np.linspace(2.8, 3.8, 10).tolist(),
    "motor.torque_scale": np.linspace(0.6, 1.6, 10).tolist(),
}
FLOORS = {"speedup over FASTSim Prius, UDDS 1 s": (100.0, "at least"),
          "batch, million vehicle-steps/s": (15.0, "at least"),
          "slowest conventional or BEV / insight2000, UDDS and HWFET 1 s": (1.0, "at most"),
          "slowest series, power-split or plug-in / insight2000, UDDS and HWFET 1 s": (2.0, "at most"),
          "slowest series, power-split or plug-in batch / insight2000's, per step, UDDS 1 s": (2.0, "at most"),
          "simulate by name after the first call, ms": (1.0, "under"),
          "fresh hevsim run, s": (2.0, "under")}


def hevsim_cases() -> dict[str, tuple]:
    """name -> (one run, steps): each vehicle end to end through ``simulate``; insight2000 by name too."""
    cases = {}
    for name in HEVSIM_VEHICLES:
        vehicle = hevsim.load_vehicle(name)
        for cycle_name in ("udds", "hwfet"):
            cycle = hevsim.load_cycle(cycle_name)
            for dt in (1.0, 0.1):
                steps = round(cycle.duration_s / dt)
                cases[f"hevsim {name} {cycle_name.upper()} {dt:g} s"] = (
                    lambda v=vehicle, c=cycle, d=dt: hevsim.simulate(v, c, d, trace=False), steps)
    cases["hevsim insight2000 UDDS 1 s, by name"] = (
        lambda: hevsim.simulate("insight2000", "udds", 1.0, trace=False), round(hevsim.load_cycle("udds").duration_s))
    return cases


def fastsim_cases() -> dict[str, tuple]:
    """name -> (one run, steps) for FASTSim's run_once(), or {} when fastsim is not installed."""
    try:
        import fastsim
    except ImportError as error:
        print(f"FASTSim not timed: cannot import fastsim ({error}); pip install '.[bench]' brings fastsim==3.1.0\n")
        return {}
    cases = {}
    for label, resource_name in FASTSIM_VEHICLES.items():
        vehicle = fastsim.Vehicle.from_resource(resource_name)
        vehicle.set_save_interval(None)  # no per-step history, as hevsim keeps no trace here
        for cycle_name in ("udds", "hwfet"):
            cycle = fastsim.Cycle.from_resource(f"{cycle_name}.csv")
            steps = len(cycle.to_dict()["time_seconds"]) - 1
            cases[f"FASTSim {fastsim.__version__} {label} {cycle_name.upper()} 1 s"] = (
                lambda v=vehicle, c=cycle: fastsim.SimDrive(v, c), steps)
    return cases


BACK_TO_BACK = 3  # runs of a case in a row within each repeat


def time_alternating(cases: dict[str, tuple], repeats: int) -> tuple[dict[str, float], dict[str, float]]:
    """(back to back, after the others): median seconds per run of each case. The cases take
    turns, repeat after repeat, each running ``BACK_TO_BACK`` times in its turn; the first run of
    a turn follows the other cases, the last its own. A FASTSim case returns the simulation to
    run: only its run_once() is timed."""
    warm = {name: [] for name in cases}
    cold = {name: [] for name in cases}
    for repeat in range(repeats + 1):
        for name, (one_run, _) in cases.items():
            for turn in range(BACK_TO_BACK):
                start = time.perf_counter()
                built = one_run()
                if name.startswith("FASTSim"):
                    start = time.perf_counter()
                    built.run_once()
                elapsed = time.perf_counter() - start
                if repeat and turn == 0:  # the first round is the warm-up
                    cold[name].append(elapsed)
                elif repeat and turn == BACK_TO_BACK - 1:
                    warm[name].append(elapsed)
    return ({name: statistics.median(values) for name, values in warm.items()},
            {name: statistics.median(values) for name, values in cold.items()})


def fresh_process(arguments: list[str], env: dict | None = None) -> tuple[float, str]:
    """(wall time in s, stdout) of ``python ARGUMENTS`` in a new process, this checkout's hevsim first."""
    environment = {**os.environ, "PYTHONPATH": str(REPO / "src"), **(env or {})}
    start = time.perf_counter()
    done = subprocess.run([sys.executable, *arguments], capture_output=True, text=True, env=environment, check=True)
    return time.perf_counter() - start, done.stdout


def batch_in_fresh_process() -> dict:
    """The 10,000-variant batch in a new process (numba's cache warm): wall time, peak resident
    memory of the process before and after it, and (in a second pass) the most memory the
    batch itself held at once, as tracemalloc counts Python and NumPy allocations."""
    code = f"""
import json, resource, time, tracemalloc
import numba
import hevsim
from hevsim.batch import simulate_batch, factorial
def peak_rss_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
vehicle, cycle = hevsim.load_vehicle("insight2000"), hevsim.load_cycle("udds")
overrides = factorial({json.dumps(BATCH_OVERRIDES)})
simulate_batch(vehicle, cycle, {{"chassis.mass_kg": [1000.0]}}, dt=1.0)  # load the compiled loop
before = peak_rss_mb()
start = time.perf_counter()
frame = simulate_batch(vehicle, cycle, overrides, dt=1.0, progress=False)
wall = time.perf_counter() - start
after = peak_rss_mb()
del frame
tracemalloc.start()
frame = simulate_batch(vehicle, cycle, overrides, dt=1.0, progress=False)
held = tracemalloc.get_traced_memory()[1] / 2**20
print(json.dumps({{"variants": len(frame), "wall_s": wall, "steps": round(cycle.duration_s),
                   "rss_before_mb": before, "peak_rss_mb": after, "batch_held_mb": held,
                   "threads": numba.config.NUMBA_NUM_THREADS}}))
"""
    return json.loads(fresh_process(["-c", code])[1])


KIND_BATCH_VARIANTS = 1000


def batch_per_step_by_kind() -> dict[str, float]:
    """Seconds per vehicle-step of a batch of ``KIND_BATCH_VARIANTS`` variants (the mass from 0.9 to
    1.1 of the file's) on UDDS at 1 s, for insight2000 and each other hybrid; each loop
    compiled or loaded by a one-variant batch first."""
    cycle = hevsim.load_cycle("udds")
    seconds = {}
    for name in ("insight2000", *OTHER_HYBRIDS):
        vehicle = hevsim.load_vehicle(name)
        mass = vehicle.spec.chassis.mass_kg
        hevsim.simulate_batch(vehicle, cycle, {"chassis.mass_kg": [mass]}, dt=1.0, progress=False)
        masses = np.linspace(0.9 * mass, 1.1 * mass, KIND_BATCH_VARIANTS).tolist()
        start = time.perf_counter()
        hevsim.simulate_batch(vehicle, cycle, {"chassis.mass_kg": masses}, dt=1.0, progress=False)
        seconds[name] = (time.perf_counter() - start) / (KIND_BATCH_VARIANTS * round(cycle.duration_s))
    return seconds


def start_up_times(skip_compile: bool) -> dict[str, float]:
    """Fresh-process wall times: ``hevsim run`` with the cache warm; the first simulate, the
    first batch and the first traced run with an empty numba cache (compiling) unless skipped."""
    command = ["-m", "hevsim.cli", "run", "--vehicle", "insight2000", "--cycle", "udds"]
    times = {"fresh `hevsim run --vehicle insight2000 --cycle udds`, warm cache": fresh_process(command)[0]}
    if not skip_compile:
        timed = """
import time, hevsim
start = time.perf_counter(); hevsim.simulate("insight2000", "udds", 1.0, trace=False)
print(time.perf_counter() - start)
start = time.perf_counter(); hevsim.simulate_batch("insight2000", "udds", {"chassis.mass_kg": [1000.0]}, dt=1.0)
print(time.perf_counter() - start)
start = time.perf_counter(); hevsim.simulate("insight2000", "udds", 1.0, trace=True)
print(time.perf_counter() - start)
"""
        with tempfile.TemporaryDirectory() as cold:
            _, out = fresh_process(["-c", timed], {"NUMBA_CACHE_DIR": cold})
        first_run, first_batch, first_traced = (float(line) for line in out.split())
        times["first simulate, cold cache (compiles the loop)"] = first_run
        times["first simulate_batch after it, cold cache (the same loop: nothing to compile)"] = first_batch
        times["first simulate with a trace after them, cold cache (the same loop, traced)"] = first_traced
    return times


def report_runs(medians: dict[str, float], after_others: dict[str, float], cases: dict[str, tuple]) -> None:
    print(f"{'single run':58s} {'back to back ms':>15s} {'after the others ms':>19s} {'steps':>7s} {'steps/s':>12s}")
    for name, seconds in medians.items():
        steps = cases[name][1]
        print(f"{name:58s} {seconds * 1e3:15.3f} {after_others[name] * 1e3:19.3f} {steps:7d} {steps / seconds:12,.0f}")
    print()
    for label in FASTSIM_VEHICLES:
        for cycle_name in ("UDDS", "HWFET"):
            name = next((n for n in medians if n.startswith("FASTSim") and f"{label} {cycle_name}" in n), None)
            if name is None:
                continue
            for ours in ("insight2000", PEERS.get(label)):
                if ours is None:
                    continue
                mine = f"hevsim {ours} {cycle_name} 1 s"
                same = " (the same record)" if ours == PEERS.get(label) else ""
                print(f"time ratio FASTSim {label} / hevsim {ours}{same}, {cycle_name} at 1 s: "
                      f"{medians[name] / medians[mine]:6.1f} back to back, "
                      f"{after_others[name] / after_others[mine]:6.1f} after the others")
    print()


def kinds_over_hybrid(medians: dict[str, float], names: tuple[str, ...]) -> float:
    """The slowest of these vehicles' 1 s runs over insight2000's on the same cycle."""
    return max(medians[f"hevsim {name} {cycle} 1 s"] / medians[f"hevsim insight2000 {cycle} 1 s"]
               for name in names for cycle in ("UDDS", "HWFET"))


def report_floors(medians: dict[str, float], after_others: dict[str, float], batch: dict,
                  by_kind: dict[str, float], start_up: dict[str, float]) -> None:
    prius = [s for n, s in medians.items() if "Prius UDDS" in n]
    measured = {
        "speedup over FASTSim Prius, UDDS 1 s": prius[0] / medians["hevsim insight2000 UDDS 1 s"] if prius else None,
        "batch, million vehicle-steps/s": batch["variants"] * batch["steps"] / batch["wall_s"] / 1e6,
        "slowest conventional or BEV / insight2000, UDDS and HWFET 1 s": kinds_over_hybrid(medians, SIMPLER_KINDS),
        "slowest series, power-split or plug-in / insight2000, UDDS and HWFET 1 s":
            kinds_over_hybrid(medians, OTHER_HYBRIDS),
        "slowest series, power-split or plug-in batch / insight2000's, per step, UDDS 1 s":
            max(by_kind[name] for name in OTHER_HYBRIDS) / by_kind["insight2000"],
        "simulate by name after the first call, ms": medians["hevsim insight2000 UDDS 1 s, by name"] * 1e3,
        "fresh hevsim run, s": next(iter(start_up.values())),
    }
    print("floors")
    for name, (floor, sense) in FLOORS.items():
        value = measured[name]
        if value is None:
            verdict = "not measured (no FASTSim)"
        else:
            met = value >= floor if sense == "at least" else value <= floor if sense == "at most" else value < floor
            verdict = "met" if met else "MISSED"
        shown = "-" if value is None else f"{value:.2f}"
        print(f"  {name:55s} {shown:>8s}  ({sense} {floor:g}): {verdict}")
    prius = [s for n, s in after_others.items() if "Prius UDDS" in n]
    ours = after_others["hevsim insight2000 UDDS 1 s"]
    if prius:
        print(f"  (after the others: speedup over FASTSim Prius {prius[0] / ours:.2f}, "
              f"by name {after_others['hevsim insight2000 UDDS 1 s, by name'] * 1e3:.2f} ms)")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=25, help="timed runs per case (default 25)")
    parser.add_argument("--skip-compile", action="store_true", help="do not time a compile with an empty cache")
    args = parser.parse_args()
    # Compiled in other processes first, so that this one only loads the loops: in a process that
    # had just compiled them, FASTSim's Prius ran 3.6 times slower (171 against 47 ms on UDDS).
    compile_ahead(groups_by_topology(list(HEVSIM_VEHICLES), []))
    cases = {**hevsim_cases(), **fastsim_cases()}
    medians, after_others = time_alternating(cases, args.repeats)
    report_runs(medians, after_others, cases)
    batch = batch_in_fresh_process()
    rate = batch["variants"] * batch["steps"] / batch["wall_s"]
    print(f"batch: {batch['variants']:,} insight2000 variants on UDDS at 1 s, {batch['threads']} threads: "
          f"{batch['wall_s']:.2f} s, {rate / 1e6:.2f} million vehicle-steps/s; peak memory of the process "
          f"{batch['peak_rss_mb']:.0f} MB ({batch['rss_before_mb']:.0f} MB before the batch), "
          f"held by the batch at most {batch['batch_held_mb']:.0f} MB\n")
    by_kind = batch_per_step_by_kind()
    for name, seconds in by_kind.items():
        print(f"batch of {KIND_BATCH_VARIANTS:,} {name} variants on UDDS at 1 s: {1e9 * seconds:.0f} ns a vehicle-step "
              f"({1e-6 / seconds:.2f} million vehicle-steps/s)")
    print()
    start_up = start_up_times(args.skip_compile)
    for name, seconds in start_up.items():
        print(f"{name}: {seconds:.2f} s")
    print(f"(this process: peak memory {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB)\n")
    report_floors(medians, after_others, batch, by_kind, start_up)
    return 0


if __name__ == "__main__":
    sys.exit(main())
