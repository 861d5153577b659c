"""``simulate``: one vehicle on one drive cycle, forward-facing, fixed step, compiled loop."""

from __future__ import annotations

import numbers
import sys
import warnings
import weakref
from dataclasses import replace
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd
from numpy.lib.stride_tricks import sliding_window_view

from . import chunked
from .cycles import DriveCycle, load_cycle
from .cycles.drive_cycle import (FLUCTUATION_WARNING, FLUCTUATION_WARNING_MPS2, FluctuatingCycleWarning,
                                 OffSampleStepWarning, warn_if_gaps, warned_as)
from .errors import ARGUMENT, InputError
from .powertrains import TOPOLOGIES
from .powertrains.loop import grade_by_distance
from .results import Result, Summary, summarise, trace_frame
from .units import MPS_PER_MPH
from .vehicles import Vehicle, load_vehicle

EPA_SPEED_TOLERANCE_MPS = 2.0 * MPS_PER_MPH  # 40 CFR 86.115: ±2 mph ...
EPA_TIME_TOLERANCE_S = 1.0                   # ... of the highest and lowest point within ±1 s
# The largest step at which every shipped vehicle's fuel (a BEV's battery energy) is within 0.5 %
# of a 0.01 s step's on UDDS, HWFET, NYCC and US06: benchmarks/convergence.py prints the table.
# The loop cuts a step into pieces where a choice changes within it, so a step this long holds.
CONVERGED_STEP_S = 1.0
# The share of a cycle's positive kinetic energy a step between its samples may lose before a run
# warns (``warn_if_off_samples``): the tolerance the default step is held to.
OFF_SAMPLE_WARNING = 0.005


def epa_band(speed_mps: np.ndarray, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """The EPA trace tolerance: (lower, upper) speed at each point, m/s: the lowest and highest
    speed within ±1 s (the window cut by the cycle's ends), less and plus 2 mph."""
    half = max(int(round(EPA_TIME_TOLERANCE_S / dt_s)), 0)
    low, high = window_extreme(speed_mps, half, np.min), window_extreme(speed_mps, half, np.max)
    low -= EPA_SPEED_TOLERANCE_MPS
    high += EPA_SPEED_TOLERANCE_MPS
    return low, high


def window_extreme(values: np.ndarray, half: int, extreme) -> np.ndarray:
    """``extreme`` (np.min, np.max) of ``values`` over ±``half`` samples at each sample, written
    straight into the result: a long cycle's band costs its arrays, with no padded copy."""
    n, width = values.size, 2 * half + 1
    out = np.empty(n)
    if n >= width:
        extreme(sliding_window_view(values, width), axis=1, out=out[half:n - half])
    inner_end = n - half if n >= width else 0
    for i in (*range(min(half, n)), *range(max(inner_end, min(half, n)), n)):
        out[i] = extreme(values[max(i - half, 0):i + half + 1])
    return out


class PreparedCycle(NamedTuple):
    """A cycle on the loop's uniform grid, with its EPA band (m/s), its distance (m) and its
    grade as a function of the distance along it (a grid, m, and the grade there)."""

    uniform: DriveCycle
    band_low_mps: np.ndarray
    band_high_mps: np.ndarray
    distance_m: float
    grade_distance_m: np.ndarray
    grade: np.ndarray


# Per cycle object (cycles are immutable) and step; an entry goes when its cycle does.
_PREPARED: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def prepared_cycle(cycle: DriveCycle, dt_s: float) -> PreparedCycle:
    """The cycle resampled at ``dt_s`` with its EPA band, computed once per cycle and step: at
    dt = 1 s these cost as much as the run itself. A cycle prepared for the first time is then
    checked for fluctuation (``warn_if_fluctuating``), and each new step for where it falls
    (``warn_if_off_samples``)."""
    per_step = _PREPARED.get(cycle)
    if per_step is None or dt_s not in per_step:
        uniform = cycle.resample(dt_s)
        prepared = PreparedCycle(uniform, *epa_band(uniform.speed_mps, dt_s), uniform.distance_m, *grade_grid(uniform))
        if per_step is None:
            per_step = _PREPARED[cycle] = {}
            warn_if_gaps(cycle, stacklevel=4)
            warn_if_fluctuating(cycle)
        warn_if_off_samples(cycle, uniform, dt_s)
        per_step[dt_s] = prepared
    return per_step[dt_s]


def warn_if_fluctuating(cycle: DriveCycle) -> None:
    """A ``FluctuatingCycleWarning`` for a cycle whose changes within each second ask much more
    kinetic energy than its means over a second (``DriveCycle.fluctuation``), by a share and by
    an amount (``FLUCTUATION_WARNING``, ``FLUCTUATION_WARNING_MPS2``)."""
    fluctuation = cycle.fluctuation
    extra_mps2 = cycle.positive_kinetic_energy_mps2 * fluctuation / (1.0 + fluctuation)
    if fluctuation > FLUCTUATION_WARNING and extra_mps2 > FLUCTUATION_WARNING_MPS2:
        warnings.warn(FluctuatingCycleWarning(
            f"{warned_as(cycle)}: speed: its changes within each second ask {fluctuation:.0%} more kinetic energy than "
            "its means over a second: noise a driver would not follow? A run drives it, every wiggle at a step "
            "below 1 s; unless the car drove them, smooth the log first (--smooth SECONDS of hevsim run or batch, "
            "DriveCycle.smoothed; over a second or more)"), stacklevel=4)


def warn_if_off_samples(cycle: DriveCycle, uniform: DriveCycle, dt_s: float) -> None:
    """An ``OffSampleStepWarning`` for a step that neither lands on every sample of the cycle nor
    steps over whole numbers of them (a log's own, whose noise ``warn_if_fluctuating`` tells),
    where the cycle on the step's grid asks ``OFF_SAMPLE_WARNING`` less positive kinetic energy
    than the cycle: a step of 0.999 s on US06's 1 s samples lost 7 % of it, and the thesis car
    burnt 6.6 % less than at 1 s."""
    steps = (cycle.time_s - cycle.time_s[0]) / dt_s
    spacing = cycle.sample_spacing_s
    per_sample = dt_s / spacing
    if np.allclose(steps, np.round(steps), rtol=0.0, atol=1e-6) or \
            (per_sample >= 1.0 and abs(per_sample - round(per_sample)) <= 1e-6):
        return
    given = cycle.positive_kinetic_energy_mps2
    lost = 1.0 - uniform.positive_kinetic_energy_mps2 / given if given > 0.0 else 0.0
    if lost > OFF_SAMPLE_WARNING:
        uniform_samples = np.allclose(np.diff(cycle.time_s), spacing, rtol=1e-6, atol=0.0)
        landing = f"a step that divides {spacing:g} s" if uniform_samples else \
            "a step of which every sample's time is a whole multiple"
        warnings.warn(OffSampleStepWarning(
            f"{warned_as(cycle)}: time_s: a step of {dt_s:g} s falls between its samples ({spacing:g} s apart"
            f"{'' if uniform_samples else ' at the median'}), cutting across them: the run asks {lost:.1%} less "
            f"kinetic energy than the cycle; {landing} lands on them"), stacklevel=4)


def grade_grid(uniform: DriveCycle) -> tuple[np.ndarray, np.ndarray]:
    """The grade by distance along the cycle; for a road of one grade (a flat one), two points:
    a grid of the cycle's length would cost as much memory as the rest of a long run."""
    if np.all(uniform.grade == uniform.grade[0]):
        return grade_by_distance(np.zeros(1), uniform.grade[:1])
    travelled = np.concatenate(([0.0], np.cumsum(0.5 * (uniform.speed_mps[1:] + uniform.speed_mps[:-1])
                                                 * np.diff(uniform.time_s))))
    return grade_by_distance(travelled, uniform.grade)


def as_vehicle(vehicle: Vehicle | str | Path) -> Vehicle:
    return vehicle if isinstance(vehicle, Vehicle) else load_vehicle(vehicle)


def as_cycle(cycle: DriveCycle | str | Path) -> DriveCycle:
    return cycle if isinstance(cycle, DriveCycle) else load_cycle(cycle)


def is_number(value: object) -> bool:
    """A real number (a NumPy scalar too), not a bool, not text, not an array."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def check_number(field: str, value: object, low: float, high: float, expected: str) -> float:
    """``value`` as a float in [low, high]; ``InputError`` naming the argument otherwise. A NumPy
    scalar or 0-d array (``np.array(0.6)``) is its one Python value, so an error shows it plainly."""
    if isinstance(value, np.generic) or isinstance(value, np.ndarray) and value.ndim == 0:
        value = value.item()
    if not (is_number(value) and low <= value <= high):  # NaN fails both comparisons
        raise InputError(ARGUMENT, field, expected, value if is_number(value) or isinstance(value, str)
                         else described(value))
    return float(value)


def described(value: object) -> str:
    """What an error says it got when that is not a number: an array's shape, else the type."""
    if isinstance(value, np.ndarray):
        return f"ndarray of shape {value.shape}"
    return type(value).__name__


def check_dt(dt_s: float | None) -> float:
    """The time step, s: as given, checked; None gives the default, ``CONVERGED_STEP_S``."""
    if dt_s is None:
        return CONVERGED_STEP_S
    return check_number("dt", dt_s, 0.001, 1.0, "a time step between 0.001 and 1 s (a number)")


def check_flag(field: str, value: object) -> bool:
    if not isinstance(value, bool | np.bool_):
        raise InputError(ARGUMENT, field, "True or False", value)
    return bool(value)


def initial_soc_range(vehicle: Vehicle) -> tuple[float, float]:
    """The SOCs a run of ``vehicle`` may start from: its battery's window (0 to 1 where it has none)."""
    battery = vehicle.spec.battery
    return getattr(battery, "soc_min", 0.0), getattr(battery, "soc_max", 1.0)


def run_parameters(vehicle: Vehicle, soc_initial: float | None, engine_temperature_c: float | None,
                   ambient_c: float | None) -> np.ndarray:
    """The vehicle's parameter vector with this run's initial state and conditions."""
    declaration = TOPOLOGIES[vehicle.kind].DECLARATION
    parameters = vehicle.parameters.copy()
    if soc_initial is not None:
        if "soc" not in declaration.state:
            raise InputError(vehicle.source, "soc_initial", "no initial SOC: this vehicle has no traction battery",
                             soc_initial)
        low, high = initial_soc_range(vehicle)
        parameters[declaration.P.SOC_INITIAL] = check_number("soc_initial", soc_initial, low, high,
                                                              f"a state of charge between {low:g} and {high:g}")
    if ambient_c is not None:
        ambient_c = check_number("ambient_c", ambient_c, -40.0, 50.0, "an ambient temperature between -40 and 50 °C")
    if engine_temperature_c is not None:
        engine_temperature_c = check_number("engine_temperature_c", engine_temperature_c, -40.0, 130.0,
                                            "an engine temperature between -40 and 130 °C")
    for field, given in (("engine_temperature_c", engine_temperature_c), ("ambient_c", ambient_c)):
        absent = no_warm_up_model(vehicle) if given is not None else None
        if absent is not None:  # a cold start asked of an always-warm engine had run warm
            raise InputError(vehicle.source, field, f"no {field}: {absent}", given)
    if ambient_c is not None:
        parameters[declaration.P.AMBIENT_C] = ambient_c
    if engine_temperature_c is not None:
        parameters[declaration.P.ENGINE_TEMPERATURE_INITIAL_C] = engine_temperature_c
    return parameters


def no_warm_up_model(vehicle: Vehicle) -> str | None:
    """Why the vehicle's engine has no warm-up model to start cold or put in other air (no engine;
    none in its topology or its file; the model switched off), or None where it has one."""
    declaration = TOPOLOGIES[vehicle.kind].DECLARATION
    engine = getattr(vehicle.spec, "engine", None)
    if engine is None:
        return "this vehicle has no engine"
    if "thermal_model" not in declaration.parameters:
        return f"this vehicle's engine has no warm-up model (a {vehicle.kind} powertrain has none: it is always warm)"
    if vehicle.parameters[declaration.P.THERMAL_MODEL] <= 0.0:
        if getattr(engine, "thermal", None) is None:
            return "this vehicle's engine has no warm-up model (its file gives no engine.thermal: it is always warm)"
        return "this vehicle's engine warm-up model is switched off (it is always warm)"
    return None


def simulate(vehicle: Vehicle | str | Path, cycle: DriveCycle | str | Path, dt: float | None = None, *,
             soc_initial: float | None = None, engine_temperature_c: float | None = None,
             ambient_c: float | None = None, trace: bool = True,
             trace_to: Callable[[pd.DataFrame], None] | None = None, strategy: str | None = None) -> Result:
    """Drive ``vehicle`` over ``cycle`` with a fixed step of ``dt`` seconds (default: the
    largest step at which results have converged, ``CONVERGED_STEP_S``).

    ``vehicle`` and ``cycle`` may be objects, shipped names or file paths. ``soc_initial``
    overrides the vehicle file's initial state of charge; ``engine_temperature_c`` starts the
    engine at that temperature (default: warm) and ``ambient_c`` sets the air temperature
    (default 25 °C), both only for a vehicle with an engine warm-up model (``InputError`` for
    any other: its engine is always warm). Returns a
    ``Result`` whose ``summary`` has the run totals and whose ``trace`` (unless
    ``trace=False``) has one row per step with every component's signals. ``trace_to``, a
    function, receives the trace instead, in pieces of at least ``chunked.CHUNK_STEPS`` rows
    (the last may be shorter; DataFrames of the same columns) as the run makes them, so that a trace written to disk
    does not grow the run's memory; the Result then has no trace. ``strategy`` replaces the
    vehicle's own by an optimising one (``optimal``): "dp" (the dynamic programme's optimum,
    replayed through this model), "ecms" (adaptive) or "ecms_tuned" (the equivalence factor that
    ends the cycle charge-balanced); the summary's ``optimum`` says what it found. A logged
    cycle with noise a driver would not follow gives a ``FluctuatingCycleWarning``
    (``warn_if_fluctuating``; ``DriveCycle.smoothed`` removes it), a step that cuts across the
    cycle's samples an ``OffSampleStepWarning`` (``warn_if_off_samples``).
    """
    vehicle, cycle, dt, trace = as_vehicle(vehicle), as_cycle(cycle), check_dt(dt), check_flag("trace", trace)
    parameters = run_parameters(vehicle, soc_initial, engine_temperature_c, ambient_c)
    topology = TOPOLOGIES[vehicle.kind]
    declaration = topology.DECLARATION
    prepared = prepared_cycle(cycle, dt)
    steps = prepared.uniform.time_s.size - 1
    state = topology.initial_state(parameters, prepared.uniform.speed_mps[0])
    strategy = check_strategy(vehicle, strategy)
    if strategy == "dp":
        check_dp_start(vehicle, parameters, soc_initial)
    if strategy == vehicle.strategy:
        loops, maps, optimum = topology.STRATEGIES[strategy], vehicle.maps, {}
    else:
        def trial(loops, maps, trace: bool):  # a run before this one: the driver's gears, or shooting for a factor
            return run_whole(loops, declaration, parameters, maps, prepared, dt, state.copy(),
                             np.zeros(topology.CELLS, dtype=np.int64), trace)

        from . import optimal  # loaded only for an optimiser: SciPy and its compiled strategies

        loops, maps, optimum = optimal.loops_and_maps(strategy, vehicle, parameters, prepared, dt, trial)
    cells = np.zeros(topology.CELLS, dtype=np.int64)
    if trace_to is not None or (not trace and steps >= chunked.PROGRESS_MIN_STEPS and sys.stderr.isatty()):
        totals = chunked.run_in_pieces(loops.run, declaration, parameters, maps, prepared, dt, state,
                                       cells, checked_sink(trace_to))
        frame = None
    else:
        totals, frame = run_whole(loops, declaration, parameters, maps, prepared, dt, state, cells, trace)
    summary = summary_of(totals, vehicle, parameters, cycle, prepared, dt, initial_soc(declaration, parameters))
    return Result(summary if strategy == vehicle.strategy else replace(summary, strategy=strategy, optimum=optimum),
                  frame)


def check_strategy(vehicle: Vehicle, strategy: object) -> str:
    """The strategy to run: the vehicle's own (None, or its name), or an optimising one. Only
    text is compared with the names: an array's ``==`` has no single truth value."""
    if strategy is None or (isinstance(strategy, str) and strategy == vehicle.strategy):
        return vehicle.strategy
    from .optimal import OPTIMISING_STRATEGIES

    if not isinstance(strategy, str) or strategy not in OPTIMISING_STRATEGIES:
        raise InputError(ARGUMENT, "strategy", f"the vehicle's own ({vehicle.strategy}) or one of "
                         f"{', '.join(OPTIMISING_STRATEGIES)}",
                         strategy if isinstance(strategy, str) else type(strategy).__name__)
    return strategy


def initial_soc_range_of_dp(vehicle: Vehicle) -> tuple[float, float]:
    """The SOCs a run of ``vehicle`` by strategy dp may start from: its grid, the control window
    (the battery's, ``initial_soc_range``, for a car the DP cannot drive, which it refuses)."""
    declaration = TOPOLOGIES[vehicle.kind].DECLARATION
    if "soc_low" not in declaration.parameters:
        return initial_soc_range(vehicle)
    return float(vehicle.parameters[declaration.P.SOC_LOW]), float(vehicle.parameters[declaration.P.SOC_HIGH])


def check_dp_start(vehicle: Vehicle, parameters: np.ndarray, soc_initial: float | None) -> None:
    """InputError unless the DP's run starts within its SOC grid, the control window: from below
    it the DP had planned from a node off its grid (the Insight from 0.1 on NYCC: a price of
    stored charge below zero), from above it had found no control."""
    from .optimal import dp_models

    declaration = TOPOLOGIES[vehicle.kind].DECLARATION
    if "soc_low" not in declaration.parameters or not dp_models(vehicle, parameters):  # the DP refuses the car
        return
    (low, high), start = initial_soc_range_of_dp(vehicle), float(parameters[declaration.P.SOC_INITIAL])
    if not low <= start <= high:
        source, field = (ARGUMENT, "soc_initial") if soc_initial is not None else \
            (vehicle.source, "battery.soc_initial")
        raise InputError(source, field, f"a state of charge between {low:g} and {high:g} for strategy dp (its grid "
                         "is the control window, control.soc_low to soc_high)", start)


def checked_sink(trace_to):
    if trace_to is not None and not callable(trace_to):
        raise InputError(ARGUMENT, "trace_to", "a function that takes each piece of the trace (a DataFrame)",
                         type(trace_to).__name__)
    return trace_to


def run_whole(loops, declaration, parameters: np.ndarray, maps, prepared: PreparedCycle, dt: float,
              state: np.ndarray, cells: np.ndarray, trace: bool) -> tuple[np.ndarray, pd.DataFrame | None]:
    """One call of the compiled loop over the whole cycle: its totals, and its trace if asked.
    ``state`` is left at the run's end."""
    lay = declaration.layout
    totals = np.zeros(lay.n_totals)
    rows = np.zeros((prepared.uniform.time_s.size - 1 if trace else 1, lay.n_columns))
    loops.run(
        parameters[None], maps, np.ascontiguousarray(prepared.uniform.speed_mps), prepared.grade_distance_m,
        prepared.grade, prepared.band_low_mps, prepared.band_high_mps, dt, state[None], totals[None], rows,
        np.zeros((1, lay.n_scratch)), cells[None], trace)
    if not trace:
        return totals, None
    frame = trace_frame(rows, declaration)
    frame["time_s"] += prepared.uniform.time_s[0]
    return totals, frame


def initial_soc(declaration, parameters: np.ndarray) -> float | np.ndarray:
    """The SOC a run starts from (of each row of a batch's parameters); NaN without a battery."""
    if "soc" not in declaration.state:
        return float("nan")
    return float(parameters[declaration.P.SOC_INITIAL]) if parameters.ndim == 1 else \
        parameters[:, declaration.P.SOC_INITIAL]


def summary_of(totals: np.ndarray, vehicle: Vehicle, parameters: np.ndarray, cycle: DriveCycle,
               prepared: PreparedCycle, dt: float, soc_start: float | np.ndarray) -> Summary:
    """The Summary of one run's totals (shared by ``simulate`` and the batch); or of a batch's
    runs at once, ``totals`` and ``parameters`` a row per run, each field an array of them."""
    topology = TOPOLOGIES[vehicle.kind]
    one = parameters.ndim == 1
    recharge = topology.recharge_efficiency(parameters) if one else \
        np.array([topology.recharge_efficiency(row) for row in parameters])
    return summarise(totals if one else totals.T, topology.DECLARATION, vehicle_name=vehicle.name,
                     parameters=parameters if one else parameters.T,
                     cycle_name=cycle.name, dt_s=dt, duration_s=(prepared.uniform.time_s.size - 1) * dt,
                     cycle_distance_m=prepared.distance_m, soc_start=soc_start,
                     fuel_density_g_per_l=fuel_density(vehicle), recharge_efficiency=recharge,
                     coast_down=vehicle.spec.chassis.coast_down is not None,
                     gears=len(getattr(vehicle.maps, "overall_ratios", ())), strategy=vehicle.strategy)


def fuel_density(vehicle: Vehicle) -> float:
    """g/L of the vehicle's fuel; NaN for one without an engine."""
    engine = getattr(vehicle.spec, "engine", None)
    return np.nan if engine is None else engine.fuel_density_g_per_l
