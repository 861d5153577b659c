"""How far from optimal: a hybrid's own strategy beside adaptive ECMS, ECMS at its best constant
factor and the dynamic programme's optimum, on one cycle, from the same initial SOC.

Each run's fuel is brought to the SOC it started at with one exchange rate, the optimum's own
price of stored charge on this cycle: the co-state −∂J₀/∂SOC₀ of the DP (``optimal.Solution``),
fuel + price·(SOC_end − SOC_start)·(−1). SAE J1711's correction through repeated runs is the
project's figure for a test (``procedures``), but for strategies that steer SOC back themselves,
as ECMS and the DP do, the repetitions differ by little and its slope is noise (it put adaptive
ECMS 49 % below the optimum on WVU 5-peak); one price for every strategy is a fair comparison."""

from __future__ import annotations

import pandas as pd

from .cycles import DriveCycle
from .optimal import OPTIMISING_STRATEGIES
from .results import fuel_economy
from .simulate import as_cycle, as_vehicle, fuel_density, simulate
from .vehicles import Vehicle


def compare(vehicle: Vehicle | str, cycle: DriveCycle | str, dt: float | None = None, *,
            soc_initial: float | None = None) -> pd.DataFrame:
    """A row per strategy (the vehicle's own first, the DP's last), each from ``soc_initial``
    (default the vehicle file's): fuel at the SOC it started at (g, L/100 km, mpg), the raw
    fuel and final SOC, whether it kept to the trace, and the gap to the DP's in per cent (of
    the fuel per distance, or of the grams on a cycle that goes nowhere)."""
    vehicle, cycle = as_vehicle(vehicle), as_cycle(cycle)
    optimum = simulate(vehicle, cycle, dt, soc_initial=soc_initial, trace=False, strategy="dp").summary
    price = optimum.optimum["dp_fuel_per_soc_g"]
    runs = [simulate(vehicle, cycle, dt, soc_initial=soc_initial, trace=False, strategy=strategy).summary
            for strategy in (vehicle.strategy, *OPTIMISING_STRATEGIES[1:])] + [optimum]
    rows = []
    for s in runs:
        corrected_g = s.fuel_g + price * (s.soc_start - s.soc_end)
        l_per_100km, mpg = fuel_economy(corrected_g / fuel_density(vehicle), s.distance_m)
        rows.append({"strategy": s.strategy, "fuel_g_at_start_soc": corrected_g, "fuel_l_per_100km": l_per_100km,
                     "mpg_us": mpg, "fuel_g": s.fuel_g, "soc_start": s.soc_start, "soc_end": s.soc_end,
                     "trace_followed": s.trace_followed,
                     "steps_beyond_the_car": s.optimum.get("dp_steps_beyond_the_car", float("nan"))})
    table = pd.DataFrame(rows).set_index("strategy")
    # per distance, each run over what it drove; a car that did not move, in grams
    figure = table["fuel_l_per_100km"] if table["fuel_l_per_100km"].notna().all() else table["fuel_g_at_start_soc"]
    table["gap_to_dp_percent"] = 100.0 * (figure / figure.iloc[-1] - 1.0)
    table.attrs["fuel_per_soc_g"] = price
    return table


def optimisable_hybrids(names) -> list[str]:
    """Of ``names``, the charge-sustaining hybrids the DP can optimise (``optimal.dp_models``)."""
    from .optimal import dp_models
    from .powertrains import TOPOLOGIES

    def fits(name: str) -> bool:
        vehicle = as_vehicle(name)
        topology = TOPOLOGIES[vehicle.kind]
        return hasattr(topology, "candidate") and topology.CHARGE_SUSTAINING and dp_models(vehicle)

    return [name for name in names if fits(name)]


def gap_row(vehicle: str, cycle: str, table: pd.DataFrame) -> dict:
    """One line of the study's "how far from optimal" table."""
    own = table.index[0]
    return {"vehicle": vehicle, "cycle": cycle, "own strategy": own,
            "own L/100 km": table.loc[own, "fuel_l_per_100km"], "DP L/100 km": table.loc["dp", "fuel_l_per_100km"],
            "own gap %": table.loc[own, "gap_to_dp_percent"],
            "adaptive ECMS gap %": table.loc["ecms", "gap_to_dp_percent"],
            "tuned ECMS gap %": table.loc["ecms_tuned", "gap_to_dp_percent"],
            "every trace followed": bool(table["trace_followed"].all()),
            "DP steps beyond the car": int(table.loc["dp", "steps_beyond_the_car"])}
