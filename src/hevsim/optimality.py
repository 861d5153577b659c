"""How far from optimal: a hybrid's own strategy beside adaptive ECMS, ECMS at its best constant
factor and the dynamic programme's optimum, on one cycle, each SOC-corrected the same way
(``procedures.single_cycle``), so that no strategy gains by ending with an emptier battery."""

from __future__ import annotations

import pandas as pd

from .cycles import DriveCycle
from .optimal import OPTIMISING_STRATEGIES
from .procedures import single_cycle
from .simulate import as_cycle, as_vehicle
from .vehicles import Vehicle


def compare(vehicle: Vehicle | str, cycle: DriveCycle | str, dt: float | None = None) -> pd.DataFrame:
    """A row per strategy (the vehicle's own first, the DP's last): SOC-corrected fuel
    (L/100 km, mpg), the raw run's fuel and final SOC, and the gap to the DP's in per cent."""
    vehicle, cycle = as_vehicle(vehicle), as_cycle(cycle)
    rows = []
    for strategy in (vehicle.strategy, *OPTIMISING_STRATEGIES[1:], OPTIMISING_STRATEGIES[0]):
        test = single_cycle(vehicle, cycle, dt, trace=False, strategy=strategy)
        rows.append({"strategy": strategy, "fuel_l_per_100km_soc_corrected": test.fuel_l_per_100km_soc_corrected,
                     "mpg_us_soc_corrected": test.mpg_us_soc_corrected, "fuel_g": test.summary.fuel_g,
                     "soc_start": test.summary.soc_start, "soc_end": test.summary.soc_end,
                     "trace_followed": test.summary.trace_followed})
    table = pd.DataFrame(rows).set_index("strategy")
    optimum = table["fuel_l_per_100km_soc_corrected"].iloc[-1]
    table["gap_to_dp_percent"] = 100.0 * (table["fuel_l_per_100km_soc_corrected"] / optimum - 1.0)
    return table
