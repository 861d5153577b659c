"""How far from optimal: a hybrid's own strategy beside adaptive ECMS, ECMS at its best constant
factor and the dynamic programme's optimum, on one cycle, each made charge-sustaining the same
way, so that no strategy gains by ending with an emptier battery: SAE J1711's rule, the raw
figure where the net battery energy is within 1 % of the fuel energy, else the figure corrected
to zero net energy (``procedures.single_cycle``). (The correction's slope comes from repeated
runs; for a strategy that steers SOC back itself, as ECMS and the DP do, the repetitions differ
by little and the slope is noise, which is why the raw figure is taken where J1711 allows.)"""

from __future__ import annotations

import pandas as pd

from .cycles import DriveCycle
from .optimal import OPTIMISING_STRATEGIES
from .procedures import CHARGE_BALANCE_TOLERANCE, single_cycle
from .simulate import as_cycle, as_vehicle
from .vehicles import Vehicle


def compare(vehicle: Vehicle | str, cycle: DriveCycle | str, dt: float | None = None) -> pd.DataFrame:
    """A row per strategy (the vehicle's own first, the DP's last): charge-sustaining fuel
    (L/100 km, mpg), whether J1711 needed it corrected, the raw run's fuel and final SOC, and
    the gap to the DP's in per cent."""
    vehicle, cycle = as_vehicle(vehicle), as_cycle(cycle)
    rows = []
    for strategy in (vehicle.strategy, *OPTIMISING_STRATEGIES[1:], OPTIMISING_STRATEGIES[0]):
        test = single_cycle(vehicle, cycle, dt, trace=False, strategy=strategy)
        s = test.summary
        balanced = abs(s.battery_net_energy_j) <= CHARGE_BALANCE_TOLERANCE * s.fuel_energy_j
        rows.append({"strategy": strategy,
                     "fuel_l_per_100km": test.fuel_l_per_100km if balanced else test.fuel_l_per_100km_soc_corrected,
                     "mpg_us": test.mpg_us if balanced else test.mpg_us_soc_corrected, "soc_corrected": not balanced,
                     "fuel_g": s.fuel_g, "soc_start": s.soc_start, "soc_end": s.soc_end,
                     "trace_followed": s.trace_followed})
    table = pd.DataFrame(rows).set_index("strategy")
    table["gap_to_dp_percent"] = 100.0 * (table["fuel_l_per_100km"] / table["fuel_l_per_100km"].iloc[-1] - 1.0)
    return table
