"""Compiling ahead, on every core. numba compiles a loop the first time a process runs it, a
minute or so for each topology's strategy from a cold cache, one after another. Worker
processes can compile them side by side into numba's disk cache instead, and the calling
process then loads them: compiled functions are identified by what they are, not by the order
a process made them in (``jit.py``), so what one process compiled another finds.

A run compiles its loop as a whole, whatever the cycle, so a few seconds of one suffice.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections import defaultdict
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

BRIEF_CYCLE_S = (0.0, 60.0)  # of UDDS: the car moves off, accelerates and brakes
OPTIMISERS = ("ecms", "dp")  # ecms_tuned runs the ECMS loop


def groups_by_topology(vehicles: list[str], optimised: list[str]) -> list[list[tuple[str, str | None]]]:
    """(vehicle, strategy) runs, one group per powertrain kind, largest first: each ``vehicles``
    with its own strategy, each ``optimised`` with every optimiser. A group runs in one worker:
    an optimiser first runs the car's own strategy (for the driver's gears), and two workers
    starting a topology together would both compile its loops."""
    from .vehicles import load_vehicle

    groups = defaultdict(list)
    for name in vehicles:
        groups[load_vehicle(name).kind].append((name, None))
    for name in optimised:
        groups[load_vehicle(name).kind].extend((name, strategy) for strategy in OPTIMISERS)
    return sorted(groups.values(), key=len, reverse=True)


def compile_ahead(groups: list[list[tuple[str, str | None]]], workers: int | None = None) -> int:
    """Run each group's runs briefly in worker processes, ``workers`` of them at a time (None:
    one per core), so that numba's disk cache holds their loops. Returns how many workers ran:
    none where there are fewer than two of them or of groups, as one process gains nothing. A
    worker that fails is let be: the run it was to prepare compiles its loops itself, and meets
    the same error with its own message."""
    count = min(workers or os.cpu_count() or 1, len(groups))
    if count < 2:
        return 0
    with ThreadPoolExecutor(count) as pool:  # each thread waits on one worker process
        list(pool.map(compile_in_a_worker, groups))
    return count


def compile_in_a_worker(group: list[tuple[str, str | None]]) -> None:
    """``drive_briefly(group)`` in a new Python process running this copy of hevsim (a process
    of its own rather than a multiprocessing child, which would run the caller's script again)."""
    package_root = str(Path(__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in (package_root, os.environ.get("PYTHONPATH")) if p)}
    subprocess.run([sys.executable, "-m", __name__, json.dumps(group)], env=env, capture_output=True, check=False)


def drive_briefly(group: list[tuple[str, str | None]]) -> None:
    """Each (vehicle, strategy) of ``group`` on the first minute of UDDS."""
    from .cycles import load_cycle
    from .simulate import simulate

    brief = load_cycle("udds").segment(*BRIEF_CYCLE_S, name="udds_first_minute")
    for vehicle, strategy in group:
        simulate(vehicle, brief, trace=False, strategy=strategy)


if __name__ == "__main__":
    drive_briefly(json.loads(sys.argv[1]))
