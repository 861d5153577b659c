"""A plug-in hybrid's test: charge-depleting, then charge-sustaining, weighted by the share of
driving each covers (SAE J1711, with SAE J2841's fleet utility factor).

The charge-depleting (CD) test drives the cycle again and again from a full battery until the
engine has run (the transition cycle). Its electric range is the distance driven before the
engine first starts: the cycles driven on electricity alone, each once, and the transition
cycle's distance to that start. Its consumption is the wall (AC) energy per distance of the
cycles driven on electricity alone. The cycles are driven at most as many times as the usable
battery lasts at the first cycle's consumption, with a margin (``depleting_cap``); an engine that
has not started by then, or a cycle that does not deplete the battery, leaves the range not
reached: NaN, with ``electric_range_reached`` False, never a figure. The charge-sustaining (CS)
test is the hybrid's SOC-corrected fuel economy (``procedures.single_cycle``), started where the
CD phase hands over (mid-way between the strategy's soc_low and soc_high). The utility factor
UF(R) is the share of the fleet's driving done within a range R of a charge; the weighted figures
are UF·E_CD per distance of electricity and (1 − UF)·fuel_CS of fuel.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import NamedTuple

import numpy as np

from .cycles import DriveCycle
from .errors import InputError
from .powertrains import TOPOLOGIES
from .procedures import single_cycle
from .results import Result, Summary
from .simulate import as_cycle, as_vehicle, simulate
from .units import J_PER_KWH, M_PER_MILE
from .vehicles import Vehicle

# SAE J2841 (2010), fleet utility factor (FUF), as 40 CFR 600.116-12 tabulates it: normalising
# distance ND = 399 miles and UF(d) = 1 − exp(−Σ C_i·(d/ND)^i), i = 1..6.
J2841_NORMALISING_DISTANCE_M = 399.0 * M_PER_MILE
J2841_FLEET_COEFFICIENTS = (10.52, -7.282, -26.37, 79.08, -77.36, 26.07)
# The charge-depleting cycles driven: the usable SOC over the first cycle's SOC drop, times this
# margin (an Rint pack's charge per cycle grows as its voltage falls), and at most so many.
DEPLETION_MARGIN = 1.5
MAX_DEPLETING_CYCLES = 1000


def fleet_utility_factor(distance_m: float) -> float:
    """SAE J2841's fleet utility factor at a charge-depleting range, 0..1 (dimensionless)."""
    x = distance_m / J2841_NORMALISING_DISTANCE_M
    return 1.0 - math.exp(-sum(c * x ** (i + 1) for i, c in enumerate(J2841_FLEET_COEFFICIENTS)))


@dataclass(frozen=True)
class PluginTest:
    """One cycle's plug-in test: CD range and consumption, CS fuel, and the UF-weighted figures."""

    cycle: str
    electric_range_m: float            # NaN if not reached (the engine did not start within the cap)
    electric_range_reached: bool
    depleting_cycles: int              # driven on electricity alone
    cd_wall_kwh_per_100km: float       # AC energy from the wall per distance, CD cycles
    cd_battery_kwh_per_100km: float    # the battery's net terminal energy per distance, CD cycles
    cs_fuel_l_per_100km: float         # SOC-corrected (SAE J1711)
    cs_mpg_us: float
    utility_factor: float
    weighted_fuel_l_per_100km: float
    weighted_wall_kwh_per_100km: float

    def to_dict(self) -> dict:
        return asdict(self)


class Depletion(NamedTuple):
    """The charge-depleting test's runs: the cycles driven on electricity alone, and the
    transition cycle, in which the engine first runs (None if it had not by ``depleting_cap``)."""

    electric: list[Summary]
    transition: Result | None


def depleting_cap(first: Summary, soc_floor: float) -> int:
    """How many cycles the charge-depleting test drives at most: enough for the battery to go from
    the first cycle's start SOC to its floor at that cycle's SOC drop, n = 1 + ⌈margin·(SOC₀ −
    SOC_floor)/ΔSOC⌉ (``DEPLETION_MARGIN``), at most ``MAX_DEPLETING_CYCLES``; 1 if the cycle
    does not deplete the battery."""
    drop = first.soc_start - first.soc_end
    if drop <= 0.0:
        return 1
    return min(1 + math.ceil(DEPLETION_MARGIN * (first.soc_start - soc_floor) / drop), MAX_DEPLETING_CYCLES)


def depleting_runs(vehicle: Vehicle, cycle: DriveCycle, dt: float | None) -> Depletion:
    """The cycle from the vehicle's initial SOC, again from where each ended, up to and including
    the first cycle in which the engine runs, or up to ``depleting_cap`` cycles without it. Only
    the transition cycle keeps its trace (the Volt's 54 NYCC cycles had each kept theirs)."""
    electric, soc, cap = [], None, MAX_DEPLETING_CYCLES
    while len(electric) < cap:
        summary = simulate(vehicle, cycle, dt, soc_initial=soc, trace=False).summary
        if summary.engine_on_s > 0.0:  # the transition cycle, driven again for where its engine starts
            return Depletion(electric, simulate(vehicle, cycle, dt, soc_initial=soc, trace=True))
        electric.append(summary)
        cap = depleting_cap(electric[0], vehicle.spec.battery.soc_min)
        soc = summary.soc_end
    return Depletion(electric, None)


def first_start_distance_m(run: Result, engine_on_modes: tuple[str, ...]) -> float:
    """How far into a run its engine first runs, m (a run in which it does)."""
    on = run.trace["mode"].astype(str).isin(engine_on_modes).to_numpy()
    return float(run.trace.distance_m.to_numpy()[np.argmax(on)])


def plug_in(vehicle: Vehicle) -> Vehicle:
    """The vehicle, if it is a plug-in hybrid: an engine, and a battery charged from the grid."""
    topology = TOPOLOGIES[vehicle.kind]
    if not topology.DECLARATION.engine_on_modes or math.isnan(topology.recharge_efficiency(vehicle.parameters)):
        raise InputError(vehicle.source, "charger", "a plug-in hybrid (an engine, and a battery charged from the "
                                                    "grid through a charger)", vehicle.kind)
    return vehicle


def plugin_test(vehicle: Vehicle | str, cycle: DriveCycle | str, dt: float | None = None) -> PluginTest:
    """SAE J1711's CD and CS tests of a plug-in hybrid on ``cycle``, UF-weighted."""
    vehicle, cycle = plug_in(as_vehicle(vehicle)), as_cycle(cycle)
    electric, transition = depleting_runs(vehicle, cycle, dt)
    reached = transition is not None
    electric_range = sum(r.distance_m for r in electric) + first_start_distance_m(
        transition, TOPOLOGIES[vehicle.kind].DECLARATION.engine_on_modes) if reached else math.nan
    distance = sum(r.distance_m for r in electric)
    wall_j = sum(r.wall_energy_j for r in electric)
    battery_j = sum(r.battery_net_energy_j for r in electric)
    control = vehicle.spec.control
    cs = single_cycle(vehicle, cycle, dt, soc_initial=0.5 * (control.soc_low + control.soc_high), trace=False)
    uf = fleet_utility_factor(electric_range) if reached else math.nan
    per_100km = 1e5 / J_PER_KWH / distance if distance > 0.0 else math.nan
    return PluginTest(cycle.name, electric_range, reached, len(electric), wall_j * per_100km, battery_j * per_100km,
                      cs.fuel_l_per_100km_soc_corrected, cs.mpg_us_soc_corrected, uf,
                      (1.0 - uf) * cs.fuel_l_per_100km_soc_corrected, uf * wall_j * per_100km)
