"""Test procedures on top of ``simulate``: charge-sustaining (SOC-corrected) fuel economy, and
the EPA city (FTP-75) and highway (HWFET) tests as the standards run them.

An HEV's fuel figure means nothing unless its battery ends where it began. SAE J1711 accepts a
test whose net battery energy change is within 1 % of the fuel energy; hevsim repeats the test
from the state of charge where the previous repetition ended until it is (the physical
meaning: the car driving the cycle again and again settles into charge balance), then applies
J1711's linear correction through the last two repetitions to read the figure at exactly zero
net energy, so that it does not depend on where within the 1 % the balancing stopped. A strategy
whose SOC swings over several cycles (a thermostat's) never settles so: its repetitions then
bracket balance, and the SOC a balanced run starts from is found between them by Brent's method.
Where the net energy jumps across balance between them instead (a start of the thermostat's genset
moving into another bag), the repetitions have settled into a cycle of tests that brings the SOC
back where it began: that cycle, weighed as one test, is the balanced figure.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from functools import partial
import itertools

import numpy as np
import pandas as pd

from .components.engine_thermal import soak_temperature
from .cycles import DriveCycle, load_cycle
from .errors import InputError
from .powertrains import TOPOLOGIES
from .results import Result, Summary, fuel_economy
from .simulate import (as_cycle, as_vehicle, check_dp_start, check_flag, checked_sink, initial_soc_range,
                       initial_soc_range_of_dp, no_warm_up_model, simulate)
from .units import L_PER_US_GALLON, M_PER_MILE
from .vehicles import Vehicle

CHARGE_BALANCE_TOLERANCE = 0.01   # SAE J1711: |net battery energy| ≤ 1 % of the fuel energy
MAX_REPETITIONS = 12
MAX_SEARCH_RUNS = 24              # runs of the search for a balanced start SOC between bracketing repetitions
PROBE_SOC_STEP = 0.05             # how far from the settled SOC a probe for the correction's slope starts
SLOPE_SHARE = 0.1                 # of the tolerance: two repetitions nearer in net energy give no slope
# At most 5 J of fuel per J of net battery energy: an engine, generator and charge of 20 %
# together, below any hybrid's; a correction's slope beyond it is round-off, not the car.
MOST_FUEL_PER_BATTERY_J = 5.0
# The share of a run's energy throughput below which its net battery energy moves no figure
# hevsim prints: a car that burns nothing and ends where it began is balanced (the series hybrid
# down a 10-minute descent, 3 J of its 12 MJ, had read as not converged).
NEGLIGIBLE = 1e-6
FTP_COLD_PHASE_S = (0.0, 505.0)   # 40 CFR 86.130/86.144: UDDS bag 1 (transient)
FTP_STABILISED_PHASE_S = (505.0, 1369.0)
FTP_SOAK_S = 600.0                # 10-minute hot soak before the hot-start repeat of bag 1
FTP_WEIGHTS = (0.43, 0.57)        # 40 CFR 600.113: cold and hot weighting
TEST_CYCLES = {"ftp75": "udds", "hwfet_epa": "hwfet"}  # the shipped cycle each test drives
TraceSink = Callable[[str, pd.DataFrame], None]  # (the run's cycle or phase, a piece of its trace)
FTP_PHASES = ("ftp75_cold", "ftp75_stabilised", "ftp75_hot")
# A hybrid's FTP has a fourth bag, the stabilised phase driven again after the hot one (40 CFR
# 600.115-11(c), SAE J1711): a hybrid's engine runs in each stabilised phase as its SOC has it, so
# the 3-bag test's one stabilised bag, counted in both halves, would weigh that bag's engine
# starts and charging twice.
FTP_HYBRID_PHASES = (*FTP_PHASES, "ftp75_hot_stabilised")


@dataclass(frozen=True)
class SocCorrection:
    """How a fuel figure was made charge-sustaining."""

    method: str                     # "charge_balanced", or "not_converged" after MAX_REPETITIONS (and a search)
    repetitions: int                # runs made, the search's too
    soc_initial: float              # of the last run
    net_battery_energy_j: float     # drawn from storage in it (negative: stored)
    net_battery_share_of_fuel: float  # NaN where no fuel was burnt
    probed: bool = False            # one more run, from another SOC, to give the correction its slope
    searched: bool = False          # the balanced start SOC found between repetitions that bracket balance
    cycle: int = 0                  # the figure is that of this many repetitions in a row, balanced together

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class Test:
    """A test result: the raw runs (from the vehicle's own initial SOC), the last charge-balancing
    repetition (or cycle of them, one run after another: ``balanced_cycle``), and the fuel economy
    of each, weighted as the test prescribes."""

    name: str
    raw: tuple[Result, ...]
    balanced: tuple[Result, ...]
    correction: SocCorrection
    fuel_l: float
    fuel_l_per_100km: float
    mpg_us: float
    fuel_l_soc_corrected: float
    fuel_l_per_100km_soc_corrected: float
    mpg_us_soc_corrected: float

    @property
    def summary(self) -> Summary:
        """The first raw run's summary (the whole test's for single-cycle tests)."""
        return self.raw[0].summary

    def to_dict(self) -> dict:
        base = self.summary.to_dict() if len(self.raw) == 1 else self.identity()
        base.update(test=self.name, fuel_l=self.fuel_l, fuel_l_per_100km=self.fuel_l_per_100km,
                    mpg_us=self.mpg_us, fuel_l_soc_corrected=self.fuel_l_soc_corrected,
                    fuel_l_per_100km_soc_corrected=self.fuel_l_per_100km_soc_corrected,
                    mpg_us_soc_corrected=self.mpg_us_soc_corrected, soc_correction=self.correction.to_dict())
        if len(self.raw) > 1:
            base["phases"] = [r.summary.to_dict() for r in self.raw]
            base["phases_soc_corrected"] = [r.summary.to_dict() for r in self.balanced]
        return base

    def identity(self) -> dict:
        """What a multi-phase test's record has beside its figures, as a single cycle's summary has it."""
        s = self.summary
        return {"vehicle_name": s.vehicle_name, "cycle": self.name, "dt_s": s.dt_s,
                "powertrain_kind": s.powertrain_kind}


def net_battery_j(results: tuple[Result, ...]) -> float:
    """Energy drawn from the cells over the runs, J (negative: stored)."""
    balance = [r.summary.energy_balance_j for r in results]
    return sum(b["battery_j"] if "battery_j" in b else b["battery_chemical_j"] for b in balance)


def fuel_energy_j(results: tuple[Result, ...]) -> float:
    return sum(r.summary.fuel_energy_j for r in results)


def share_of_fuel(net_battery: float, fuel: float) -> float:
    """The net battery energy as a share of the fuel energy; NaN where no fuel was burnt (0 had read as balanced)."""
    return float(net_battery / fuel) if fuel else np.nan


def not_applicable(results: tuple[Result, ...]) -> SocCorrection:
    """The correction of a car with nothing to balance (no traction battery, or nothing but one)."""
    net = net_battery_j(results)
    return SocCorrection("not_applicable", 1, results[0].summary.soc_start, net,
                         share_of_fuel(net, fuel_energy_j(results)))


def charge_balance(run, soc_initial: float, soc_range: tuple[float, float]) -> tuple[list[tuple[Result, ...]],
                                                                                     SocCorrection]:
    """Repeat ``run(soc)`` (a tuple of phase results) from the SOC where the previous repetition
    ended until two in a row are within tolerance, so that the correction to zero net energy
    has two repetitions near balance to run through (``correction_pair``). If they never get
    there, search between the repetitions that bracket balance (``search_between``); if that
    finds no balanced run either, the cycle the repetitions settled into is the balanced result,
    appended last (``balanced_cycle``). Where no two give the correction a slope, probe from
    another SOC, inside ``soc_range``, the SOCs a run may start from."""
    soc, repetitions = soc_initial, []
    for _ in range(MAX_REPETITIONS):
        results = run(soc)
        repetitions.append(results)
        if len(repetitions) >= 2 and all(balanced(r) for r in repetitions[-2:]):
            break
        soc = results[-1].summary.soc_end
    repeated = list(repetitions)  # in the order driven: the search appends runs from other SOCs
    searched = not balanced(results) and search_between(run, repetitions)
    runs = len({id(r) for r in repetitions})  # the search re-lists two
    results = nearest_balance(repetitions)
    cycle = () if balanced(results) else balanced_cycle(repeated)
    if cycle:
        repetitions.append(cycle)
        results = cycle
    soc, net, fuel = results[0].summary.soc_start, net_battery_j(results), fuel_energy_j(results)
    method = "charge_balanced" if balanced(results) else "not_converged"
    corr = SocCorrection(method, runs, float(soc), float(net), share_of_fuel(net, fuel), searched=searched,
                         cycle=len(cycle) // len(repetitions[0]))
    if not cycle and len(repetitions) >= 2 and correction_pair(repetitions) is None:
        # The car has settled where it neither recovers nor loses charge faster: no two
        # repetitions give the correction a slope. A probe from a SOC nearer balance does.
        probe_soc = min(max(soc + (PROBE_SOC_STEP if net > 0.0 else -PROBE_SOC_STEP), soc_range[0]), soc_range[1])
        repetitions.append(run(probe_soc))
        corr = replace(corr, probed=True, repetitions=runs + 1)
    return repetitions, corr


def balanced_cycle(repeated: list[tuple[Result, ...]]) -> tuple[Result, ...]:
    """The fewest last repetitions, in the order driven, after which the SOC is back where the
    first of them began: their runs one after another, whose net battery energy is within J1711's
    1 % of one repetition's fuel energy (their mean's); () if none. A thermostat whose genset
    charges for longer than a test settles into such a cycle (advisor_small_series's FTP-75:
    SOC 0.726 → 0.515 → 0.482 → 0.726), each test charging in other bags, so that no one test is
    balanced: its figure is what the car burns driving the test again and again."""
    for length in range(2, len(repeated) + 1):
        window = repeated[-length:]
        joined = tuple(r for results in window for r in results)
        if abs(net_battery_j(joined)) <= CHARGE_BALANCE_TOLERANCE * fuel_energy_j(joined) / length:
            return joined
    return ()


def nearest_balance(repetitions: list[tuple[Result, ...]]) -> tuple[Result, ...]:
    """The repetition nearest zero net battery energy: the test's charge-balanced one."""
    return min(reversed(repetitions), key=lambda results: abs(net_battery_j(results)))


def correction_pair(repetitions: list[tuple[Result, ...]]) -> tuple[tuple[Result, ...], tuple[Result, ...]] | None:
    """(a, b) for the correction's line: b the repetition nearest balance, a the nearest of those
    whose net energy differs from b's by ``SLOPE_SHARE`` of its fuel energy at least (nearer
    ones give no slope but their fuel's round-off). A line through two repetitions near balance
    is straight enough; through one far from it, not (insight2000's FTP-75 from SOC 0.2, through
    one 5.6 % off, had read 0.7 % below the figure from any other start). None if none differs."""
    b = nearest_balance(repetitions)
    least = SLOPE_SHARE * CHARGE_BALANCE_TOLERANCE * fuel_energy_j(b)
    others = [r for r in repetitions if r is not b and abs(net_battery_j(r) - net_battery_j(b)) >= least]
    if not others or least <= 0.0:
        return None
    return min(others, key=lambda results: abs(net_battery_j(results))), b


def balanced(results: tuple[Result, ...]) -> bool:
    """SAE J1711's criterion: the net battery energy within 1 % of the fuel energy; or, where no
    fuel is burnt, a negligible share of the run's energy throughput (``NEGLIGIBLE``)."""
    return abs(net_battery_j(results)) <= max(CHARGE_BALANCE_TOLERANCE * fuel_energy_j(results),
                                              NEGLIGIBLE * sum(r.summary.energy_throughput_j for r in results))


def search_between(run, repetitions: list[tuple[Result, ...]]) -> bool:
    """Where repetitions from neighbouring start SOCs draw net energy of opposite signs, the start
    SOC between them whose run is balanced, by Brent's method on the net energy; its runs are
    appended, ordered so that the last two are the closest to balance on either side (the
    correction's bracket). False if no two repetitions bracket balance."""
    from scipy.optimize import brentq  # imported here: SciPy costs a fresh run 0.4 s it rarely needs

    ordered = sorted(repetitions, key=lambda results: results[0].summary.soc_start)
    pairs = [(a, b) for a, b in zip(ordered, ordered[1:]) if net_battery_j(a) * net_battery_j(b) < 0.0]
    if not pairs:
        return False
    bracket = min(pairs, key=lambda pair: abs(pair[0][0].summary.soc_start - pair[1][0].summary.soc_start))
    runs = {results[0].summary.soc_start: results for results in bracket}  # by start SOC: none run twice

    class Balanced(Exception):
        pass

    def net_from(soc: float) -> float:
        if soc not in runs:
            runs[soc] = run(soc)
        if balanced(runs[soc]):
            raise Balanced
        return net_battery_j(runs[soc])

    try:
        brentq(net_from, *runs, xtol=1e-9, maxiter=MAX_SEARCH_RUNS)
    except (Balanced, RuntimeError):  # RuntimeError: not balanced within MAX_SEARCH_RUNS (a jump across balance)
        pass
    best = min(runs.values(), key=lambda results: abs(net_battery_j(results)))
    partner = min((r for r in runs.values() if r is not best and net_battery_j(r) * net_battery_j(best) <= 0.0),
                  key=lambda results: abs(net_battery_j(results)))
    repetitions.extend(r for r in list(runs.values())[2:] if r is not best and r is not partner)
    repetitions.extend((partner, best))
    return True


def at_zero_net_energy(repetitions: list[tuple[Result, ...]], figures) -> np.ndarray:
    """``figures(results)`` (an array) corrected to zero net battery energy: J1711's linear
    correction through two repetitions near balance (``correction_pair``). Its slope is held to
    what battery energy can cost in fuel: 0 to ``MOST_FUEL_PER_BATTERY_J`` of fuel energy per
    joule of net battery energy."""
    pair = correction_pair(repetitions)
    a, b = pair if pair is not None else (None, nearest_balance(repetitions))
    at_b = figures(b)
    rate = np.nan
    if a is not None:
        net_a, net_b, at_a = net_battery_j(a), net_battery_j(b), figures(a)
        rate = (fuel_energy_j(b) - fuel_energy_j(a)) / (net_a - net_b)
    if not 0.0 < rate < np.inf:
        # No line to what balance costs (no slope, or drawing more cost fuel): the balanced
        # repetition's own figure, which J1711 accepts, else none.
        return at_b if balanced(b) else np.full_like(at_b, np.nan)
    if rate > MOST_FUEL_PER_BATTERY_J:
        at_a = at_b + (at_a - at_b) * (MOST_FUEL_PER_BATTERY_J / rate)
    with np.errstate(invalid="ignore"):  # a repetition without fuel has infinite mpg; its L/100 km is what counts
        return at_b + (at_a - at_b) * (0.0 - net_b) / (net_a - net_b)


def single_cycle(vehicle: Vehicle | str, cycle: DriveCycle | str, dt: float | None = None, *,
                 soc_initial: float | None = None, engine_temperature_c: float | None = None,
                 trace: bool = True, trace_to: TraceSink | None = None, strategy: str | None = None) -> Test:
    """One cycle, raw and, for a hybrid, SOC-corrected (a car without a traction battery, or
    with nothing but one, has nothing to correct: its one run is both). ``trace_to(phase,
    piece)`` receives the raw run's trace as it is made; ``strategy`` replaces the vehicle's
    own (see ``simulate``)."""
    vehicle, cycle = as_vehicle(vehicle), as_cycle(cycle)
    if strategy == "dp" and soc_initial is None:  # the balance's runs name the SOC they start from as soc_initial
        check_dp_start(vehicle, vehicle.parameters, None)
    raw_sink = first_run_only(trace_to)

    def run(soc: float | None) -> tuple[Result, ...]:
        return (simulate(vehicle, cycle, dt, soc_initial=soc, engine_temperature_c=engine_temperature_c, trace=trace,
                         trace_to=raw_sink(cycle.name), strategy=strategy),)

    if not charge_sustaining(vehicle):
        results = run(soc_initial)
        corr = not_applicable(results)
        return assemble(cycle.name, vehicle, [results], corr, weights=None)
    soc0 = parameter(vehicle, "soc_initial") if soc_initial is None else soc_initial
    soc_range = initial_soc_range_of_dp(vehicle) if strategy == "dp" else initial_soc_range(vehicle)
    repetitions, corr = charge_balance(run, soc0, soc_range)
    return assemble(cycle.name, vehicle, repetitions, corr, weights=None)


def ftp75(vehicle: Vehicle | str, dt: float | None = None, *, warm_up_model: bool = True,
          trace: bool = True, soc_initial: float | None = None, trace_to: TraceSink | None = None) -> Test:
    """EPA city test (40 CFR 86 subpart B): UDDS bag 1 from a cold engine at the test-cell
    temperature, bag 2, a 10-minute soak with the engine off, bag 1 again hot, and for a hybrid
    bag 2 again (``FTP_HYBRID_PHASES``); weighted 0.43 cold / 0.57 hot (``ftp_weighted``).
    ``warm_up_model=False`` runs it with the engine always warm (as every vehicle without an
    engine warm-up model runs it). ``soc_initial``: the raw test's first SOC (default: the
    vehicle file's)."""
    vehicle = engine_tested(as_vehicle(vehicle), "ftp75")
    warm_up_model = check_flag("warm_up_model", warm_up_model)  # "False" is true
    udds = load_cycle(TEST_CYCLES["ftp75"])
    phases = ftp_phases(vehicle)
    cold, stabilised, hot, *hot_stabilised = (
        udds.segment(*(FTP_STABILISED_PHASE_S if "stabilised" in phase else FTP_COLD_PHASE_S), name=phase)
        for phase in phases)
    name = "ftp75" if warm_up_model else "ftp75_always_warm"
    raw_sink = first_run_only(trace_to, phases=len(phases))
    if not warm_up_model and has_warm_up_model(vehicle):
        vehicle = with_parameter(vehicle, "thermal_model", 0.0)
    thermal = has_warm_up_model(vehicle)
    ambient = parameter(vehicle, "ambient_c") if thermal else None  # else warm, whatever the cell's air

    def run(soc: float | None) -> tuple[Result, ...]:
        first = simulate(vehicle, cold, dt, soc_initial=soc, engine_temperature_c=ambient, trace=trace,
                         trace_to=raw_sink(cold.name))
        second = simulate(vehicle, stabilised, dt, soc_initial=carried(first.summary.soc_end),
                          engine_temperature_c=carried(first.summary.engine_temperature_end_c), trace=trace,
                          trace_to=raw_sink(stabilised.name))
        soaked = soak_temperature(carried(second.summary.engine_temperature_end_c), ambient,
                                  parameter(vehicle, "engine_conductance_w_per_k"),
                                  parameter(vehicle, "engine_heat_capacity_j_per_k"), FTP_SOAK_S) if thermal else None
        third = simulate(vehicle, hot, dt, soc_initial=carried(second.summary.soc_end), engine_temperature_c=soaked,
                         trace=trace, trace_to=raw_sink(hot.name))
        return (first, second, third, *(
            simulate(vehicle, phase, dt, soc_initial=carried(third.summary.soc_end),
                     engine_temperature_c=carried(third.summary.engine_temperature_end_c), trace=trace,
                     trace_to=raw_sink(phase.name)) for phase in hot_stabilised))

    if not charge_sustaining(vehicle):  # no battery to balance
        results = run(soc_initial)
        corr = not_applicable(results)
        return assemble(name, vehicle, [results], corr, weights=FTP_WEIGHTS)
    repetitions, corr = charge_balance(run, parameter(vehicle, "soc_initial") if soc_initial is None else soc_initial,
                                      initial_soc_range(vehicle))
    return assemble(name, vehicle, repetitions, corr, weights=FTP_WEIGHTS)


def ftp_phases(vehicle: Vehicle) -> tuple[str, ...]:
    """The FTP-75's phases for ``vehicle``: four bags for a hybrid, three for any other car."""
    return FTP_HYBRID_PHASES if charge_sustaining(vehicle) else FTP_PHASES


def hwfet_epa(vehicle: Vehicle | str, dt: float | None = None, *, trace: bool = True,
              soc_initial: float | None = None, trace_to: TraceSink | None = None) -> Test:
    """EPA highway test (40 CFR 600 subpart B): one HWFET to precondition (from a cold engine
    and ``soc_initial``, default the vehicle file's), then the measured HWFET from the state it
    left."""
    vehicle, trace_to = engine_tested(as_vehicle(vehicle), "hwfet_epa"), checked_sink(trace_to)  # before a run
    hwfet = load_cycle(TEST_CYCLES["hwfet_epa"])
    ambient = parameter(vehicle, "ambient_c") if has_warm_up_model(vehicle) else None
    warm_up = simulate(vehicle, hwfet, dt, engine_temperature_c=ambient, trace=False, soc_initial=soc_initial)
    test = single_cycle(vehicle, hwfet, dt, soc_initial=carried(warm_up.summary.soc_end),
                        engine_temperature_c=carried(warm_up.summary.engine_temperature_end_c), trace=trace,
                        trace_to=trace_to)
    return replace(test, name="hwfet_epa")


def first_run_only(trace_to: TraceSink | None, phases: int = 1):
    """``sink(phase)``: for the first ``phases`` runs (the raw test) a function passing each piece
    of their trace to ``trace_to(phase, piece)``; None for every later run (the repetitions that
    balance the charge, whose traces nobody reads). ``trace_to`` is checked here, before it is
    wrapped: ``functools.partial`` of what is no function raises a TypeError."""
    checked_sink(trace_to)
    calls = itertools.count()

    def sink(phase: str):
        if trace_to is None or next(calls) >= phases:
            return None
        return partial(trace_to, phase)

    return sink


def engine_tested(vehicle: Vehicle, test: str) -> Vehicle:
    """The vehicle, if the fuel-economy test applies to it: EPA tests a BEV by another procedure."""
    if not hasattr(vehicle.spec, "engine"):
        raise InputError(vehicle.source, "powertrain.kind", f"a vehicle with an engine for {test}, a fuel-economy "
                         "test (EPA's BEV test, SAE J1634, is not modelled: run udds or hwfet)", vehicle.kind)
    return vehicle


def carried(state_end: float) -> float | None:
    """A state a run ended in (its SOC, its engine's temperature), for the next phase to start
    from; None where the run has none (NaN: no battery, no warm-up model)."""
    return None if np.isnan(state_end) else float(state_end)


def has_warm_up_model(vehicle: Vehicle) -> bool:
    """Whether the vehicle's engine warms up (its topology has the lumped thermal model, and its
    file turns it on); without one an engine is always warm."""
    return no_warm_up_model(vehicle) is None


def charge_sustaining(vehicle: Vehicle) -> bool:
    """A hybrid, whose fuel figure holds only with its battery back where it began."""
    return TOPOLOGIES[vehicle.kind].CHARGE_SUSTAINING


def parameter(vehicle: Vehicle, name: str) -> float:
    """A value of the vehicle's parameter record, by its slot name (SI)."""
    return float(vehicle.parameters[TOPOLOGIES[vehicle.kind].DECLARATION.P[name.upper()]])


def with_parameter(vehicle: Vehicle, name: str, value: float) -> Vehicle:
    changed = vehicle.parameters.copy()
    changed[TOPOLOGIES[vehicle.kind].DECLARATION.P[name.upper()]] = value
    return vehicle.with_parameters(changed)


def assemble(name: str, vehicle: Vehicle, repetitions, corr: SocCorrection, weights) -> Test:
    """Raw figures from the first repetition (the vehicle's own initial SOC), corrected ones at
    zero net battery energy (the raw ones if there was nothing to correct)."""
    engine = getattr(vehicle.spec, "engine", None)
    density = engine.fuel_density_g_per_l if engine is not None else np.inf  # no engine: no fuel

    def figures(results) -> np.ndarray:
        return np.array(economy(results, density, weights))

    raw = figures(repetitions[0])
    if len(repetitions) == 1:
        return Test(name, tuple(repetitions[0]), tuple(repetitions[0]), corr, *raw, *raw)
    if corr.cycle:  # balanced as it is: no line to single runs, whose fuel is a share of the cycle's
        fuel_l, l_per_100km, _ = figures(repetitions[-1])
        fuel_l /= corr.cycle  # a test's share
        return Test(name, tuple(repetitions[0]), tuple(repetitions[-1]), corr, *raw, fuel_l, l_per_100km,
                    us_mpg(l_per_100km))
    fuel_l, l_per_100km, _ = at_zero_net_energy(repetitions, figures)
    mpg = us_mpg(l_per_100km)  # from the corrected L/100 km, not interpolated
    return Test(name, tuple(repetitions[0]), tuple(nearest_balance(repetitions)), corr, *raw, fuel_l, l_per_100km,
                mpg)


def us_mpg(l_per_100km: float) -> float:
    """US miles per gallon of a consumption in L/100 km: infinite where none is burnt, NaN where unknown."""
    return L_PER_US_GALLON / (l_per_100km / 1e5 * M_PER_MILE) if l_per_100km != 0.0 else np.inf


def economy(results, density_g_per_l: float, weights) -> tuple[float, float, float]:
    """(fuel L, L/100 km, US mpg) of a test; weighted for the FTP-75 as 40 CFR 600.113 does."""
    fuel_l = [r.summary.fuel_g / density_g_per_l for r in results]
    distance_m = [r.summary.distance_m for r in results]
    if weights is None:
        l_per_100km, mpg = fuel_economy(sum(fuel_l), sum(distance_m))
        return sum(fuel_l), float(l_per_100km), float(mpg)
    return (sum(fuel_l), *ftp_weighted(fuel_l, distance_m, weights))


def ftp_weighted(fuel_l, distance_m, weights=FTP_WEIGHTS) -> tuple[float, float]:
    """FTP composite (40 CFR 600.113): gal/mi = 0.43·(Y_c + Y_s)/(D_c + D_s) + 0.57·(Y_h + Y_s)/(D_h + D_s),
    Y fuel and D distance of the cold, stabilised and hot phases; for a hybrid's four
    (40 CFR 600.115-11(c)), 0.43·(Y₁ + Y₂)/(D₁ + D₂) + 0.57·(Y₃ + Y₄)/(D₃ + D₄), its hot UDDS
    with a stabilised phase of its own; for a cycle of such tests driven one after another
    (``balanced_cycle``), each bag's fuel and distance summed over the tests. Returns (L/100 km,
    US mpg)."""
    if len(fuel_l) == 3:  # the stabilised bag stands in for both halves' second bag
        fuel_l, distance_m = (*fuel_l, fuel_l[1]), (*distance_m, distance_m[1])
    (y1, y2, y3, y4), (d1, d2, d3, d4) = (np.reshape(np.asarray(x, dtype=float), (-1, 4)).sum(axis=0)
                                          for x in (fuel_l, distance_m))
    cold_w, hot_w = weights
    l_per_m = cold_w * (y1 + y2) / (d1 + d2) + hot_w * (y3 + y4) / (d3 + d4)
    return l_per_m * 1e5, us_mpg(l_per_m * 1e5)


TESTS = {"ftp75": ftp75, "hwfet_epa": hwfet_epa}


def test_phases(test: str, vehicle: Vehicle) -> tuple[str, ...]:
    """The runs of a test whose traces a user gets (the raw ones), by name."""
    return ftp_phases(vehicle) if test == "ftp75" else ("hwfet",)
