"""How far a result moves with the time step: every shipped vehicle on UDDS, HWFET, NYCC and
US06 (or on every shipped cycle), at steps from 1 s down, against a 0.01 s step.

    python benchmarks/convergence.py                # the four cycles the default step is chosen on
    python benchmarks/convergence.py --all-cycles   # every shipped cycle

The figure is the fuel burnt, or where the 0.01 s run burns none (a BEV; a plug-in or series car
whose engine never starts on the cycle) the net energy drawn at the battery's terminals. A step "converges" when the figure is within 0.5 % of the 0.01 s one on
every cycle; the last column of the summary is the largest step that does, per vehicle.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "src"))  # time this checkout, installed or not

import hevsim

CYCLES = ("udds", "hwfet", "nycc", "us06")
STEPS_S = (1.0, 0.5, 0.2, 0.1)
REFERENCE_S = 0.01
TOLERANCE = 0.005


def deviations(vehicle: str, cycles: tuple[str, ...]) -> dict[str, dict[float, float]]:
    """cycle -> step -> relative deviation of the figure from the 0.01 s step's."""
    table = {}
    for cycle in cycles:
        reference = hevsim.simulate(vehicle, cycle, REFERENCE_S, trace=False).summary
        field = "fuel_g" if reference.fuel_g > 0.0 else "battery_net_energy_j"
        table[cycle] = {dt: getattr(hevsim.simulate(vehicle, cycle, dt, trace=False).summary, field)
                        / getattr(reference, field) - 1.0 for dt in STEPS_S}
    return table


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--all-cycles", action="store_true", help="every shipped cycle, not only the four")
    cycles = tuple(hevsim.list_cycles()) if parser.parse_args().all_cycles else CYCLES
    width = max(len(cycle) for cycle in cycles) + 2
    header = f"{'vehicle':28s}{'cycle':{width}s}" + "".join(f"{f'{dt:g} s':>10s}" for dt in STEPS_S)
    print(f"deviation from a {REFERENCE_S:g} s step (fuel; the battery's net energy where none is burnt)\n{header}")
    largest = {}
    for vehicle in hevsim.list_vehicles():
        table = deviations(vehicle, cycles)
        for cycle, row in table.items():
            print(f"{vehicle:28s}{cycle:{width}s}" + "".join(f"{100 * row[dt]:+9.3f}%" for dt in STEPS_S))
        within = [dt for dt in STEPS_S if all(abs(row[dt]) <= TOLERANCE for row in table.values())]
        largest[vehicle] = max(within) if within else None
    print(f"\nlargest step within {100 * TOLERANCE:g} % on every cycle")
    for vehicle, dt in largest.items():
        kind = hevsim.load_vehicle(vehicle).kind
        shown = "none of these" if dt is None else f"{dt:g} s"
        print(f"  {vehicle:28s}{kind:14s}{shown}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
