"""Full-throttle performance: acceleration and passing times, top speed and gradeability.

Each figure is a run of the forward loop (``simulate``) on a demand the car cannot follow: the
driver asks for more than the powertrain can give, the loop finds the fastest speed it can
deliver at every step, and the trace's limit column names what bound it. No separate
"performance model" is involved: the same engine, machine, battery, gearbox and strategy as on a
drive cycle, at their limits.

Definitions (SAE J1491, "Vehicle Acceleration Measurement", measures the same quantities on a
level road; the test procedure there is the driver's, the figures here are the model's):
- 0–60 mph and 0–100 km/h: from rest, the time from the demand's start to the speed;
- 50–70 mph passing: from a steady 50 mph, the time to 70 mph;
- top speed: the speed held at the end of a long full-throttle run, the car neither speeding up
  nor slowing and its battery's charge no longer falling (a hybrid's battery may be at its floor
  by then, as on a real car's sustained run; a car whose battery is its only source holds it
  until the battery runs out, where it is read);
- gradeability at 55 mph: the steepest grade on which the car holds 55 mph within the EPA's
  ±2 mph trace tolerance for ``HOLD_S``, from the vehicle's initial SOC.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .batch import variant
from .cycles import DriveCycle
from .simulate import EPA_SPEED_TOLERANCE_MPS, as_vehicle, check_dt, simulate
from .units import MPS_PER_KMH, MPS_PER_MPH
from .vehicles import Vehicle

DEMAND_MPS = 90.0        # asked of every car, above any shipped car's top speed: it goes as fast as it can
DEMAND_RAMP_S = 1.0      # the demand rises to DEMAND_MPS over this long: beyond any car from the first step
REST_S = 2.0             # at rest before a launch
CRUISE_S = 10.0          # at the initial speed before a passing run, so the gear and state settle
SPRINT_S = 60.0          # long enough for every acceleration figure
# Long enough for every shipped car to settle, its battery drained to its floor or in balance:
# the Volt's speed still falls 855 s into the run, its battery at its floor from 466 s.
TOP_SPEED_RUN_S = 1200.0
SETTLED_WINDOW_S = 30.0           # the end of the run over which a settled car's speed and charge are steady
SETTLED_ACCELERATION_MPS2 = 1e-3  # a mean acceleration within ± this over the window: the speed is held
SETTLED_SOC_FALL = 1e-4           # a SOC falling by more than this over the window: the battery still runs down
# How the top speed was held at the run's end -> what the table says of it.
TOP_SPEED_STATUS = {"sustained": "", "still_accelerating": "still accelerating: a lower bound",
                    "still_slowing": "still slowing: an upper bound",
                    "battery_running_down": "its battery still running down: an upper bound",
                    "battery_ran_out": "its battery ran out before the car held a speed: its peak, not a speed held"}
# A step at which every figure of every shipped vehicle is within 0.1 % of a quarter of it. At
# full throttle a gear is chosen step by step, so a shift moves with the step: at 0.1 s and 0.05 s
# the Insight's 50-70 mph time is 0.6 % and 0.7 % off a 0.005 s step's; from 0.025 s, 0.1 %.
PERFORMANCE_STEP_S = 0.025
HOLD_S = 60.0            # how long a grade must be held at 55 mph
GRADE_BRACKET = (0.0, 0.6)   # rise/run searched for gradeability
GRADE_RESOLUTION = 1e-4      # rise/run


class RoadTest(NamedTuple):
    """A published figure, and the mass of the car that was tested where it differs from the
    vehicle file's (a road test carries a driver, not the EPA's 136 kg load)."""

    value: float  # s: every published figure is one of SPRINTS' times
    source: str
    mass_kg: tuple[float, float, float] | None = None   # (low, central, high); None: the vehicle file's mass
    mass_source: str = ""


# The EU's convention for a driver's mass ("mass in running order", Regulation (EU) 1230/2012, Art. 2).
DRIVER_KG = 75.0
LIGHT_DRIVER_KG = 60.0
INSIGHT_ROAD_TEST_CURB_KG = 856.0  # the road test's own "856 kg (1887 lbs)": the car with air conditioning

# Published road-test figures: vehicle -> figure -> RoadTest.
PUBLISHED = {
    "insight2000": {"zero_to_100_kmh_s": RoadTest(
        10.9, "T. Hofmann, \"2001 Honda Insight Road Test\", Canadian Auto Press, 1 Jan 2001: 0-100 km/h \"just "
              "under 11 seconds\"; the car \"856 kg (1887 lbs)\"",
        (INSIGHT_ROAD_TEST_CURB_KG + LIGHT_DRIVER_KG, INSIGHT_ROAD_TEST_CURB_KG + DRIVER_KG, 1000.0),
        "the road test's 856 kg plus a 75 kg driver; from a 60 kg driver to the EPA test mass, 1,000 kg, as "
        "with a passenger or instruments (the road test does not state its load)")},
    "leaf2016": {"zero_to_60_mph_s": RoadTest(
        10.0, "FASTSim vehicle database (NREL), row \"2016 Nissan Leaf 30 kWh\", val0_to60_mph (the database "
              "does not name its source)")},
}
FIGURES = {  # field -> (label, unit)
    "zero_to_60_mph_s": ("0-60 mph", "s"), "zero_to_100_kmh_s": ("0-100 km/h", "s"),
    "passing_50_to_70_mph_s": ("50-70 mph", "s"), "top_speed_kmh": ("top speed", "km/h"),
    "gradeability_55_mph_percent": ("gradeability at 55 mph", "%"),
}


# Acceleration figures: field -> (from m/s, to m/s, seconds held at the start speed before the demand).
SPRINTS = {"zero_to_60_mph_s": (0.0, 60.0 * MPS_PER_MPH, REST_S),
           "zero_to_100_kmh_s": (0.0, 100.0 * MPS_PER_KMH, REST_S),
           "passing_50_to_70_mph_s": (50.0 * MPS_PER_MPH, 70.0 * MPS_PER_MPH, CRUISE_S)}


@dataclass(frozen=True)
class Performance:
    """One vehicle's full-throttle figures (NaN where a speed is not reached: a sprint's within SPRINT_S)."""

    vehicle: str
    dt_s: float
    zero_to_60_mph_s: float
    zero_to_100_kmh_s: float
    passing_50_to_70_mph_s: float
    top_speed_kmh: float
    top_speed_status: str        # a key of TOP_SPEED_STATUS: "sustained", or why the top speed is only a bound
    top_speed_limit: str         # what bound the car at its top speed
    gradeability_55_mph_percent: float
    gradeability_55_mph_lower_bound: bool  # True: held on the steepest grade searched (GRADE_BRACKET's top)
    launch_limits: dict          # share of the 0-100 km/h run's time at each binding limit
    published: tuple = ()        # each published figure beside the model's at the tested car's mass (dicts)

    def to_dict(self) -> dict:
        return asdict(self)


def full_throttle(vehicle: Vehicle, from_mps: float, before_s: float, run_s: float, dt_s: float):
    """The trace of a run held at ``from_mps`` for ``before_s``, then asked for DEMAND_MPS."""
    time = np.array([0.0, before_s, before_s + DEMAND_RAMP_S, before_s + run_s])
    speed = np.array([from_mps, from_mps, DEMAND_MPS, DEMAND_MPS])
    cycle = DriveCycle("full_throttle", time, speed)
    return simulate(vehicle, cycle, dt_s).trace


def sprint(vehicle: Vehicle, field: str, dt_s: float) -> float:
    """One acceleration figure (a key of SPRINTS) in seconds."""
    from_mps, to_mps, before_s = SPRINTS[field]
    return time_to(full_throttle(vehicle, from_mps, before_s, SPRINT_S, dt_s), to_mps, before_s)


def time_to(trace, speed_mps: float, start_s: float) -> float:
    """Seconds from ``start_s`` until the car first reaches ``speed_mps``, interpolated between
    steps (the trace's speed is linear within a step); NaN if it never does."""
    time, speed = trace["time_s"].to_numpy(), trace["speed_mps"].to_numpy()
    after = np.flatnonzero((speed >= speed_mps) & (time >= start_s))
    if after.size == 0:
        return math.nan
    i = after[0]
    if i == 0 or speed[i] == speed[i - 1]:
        return float(time[i] - start_s)
    return float(time[i - 1] + (speed_mps - speed[i - 1]) / (speed[i] - speed[i - 1]) * (time[i] - time[i - 1])
                 - start_s)


def limit_shares(trace, start_s: float, until_s: float) -> dict[str, float]:
    """Share of the time between ``start_s`` and ``until_s`` at each binding limit."""
    window = trace[(trace["time_s"] >= start_s) & (trace["time_s"] < until_s)]
    if window.empty:
        return {}
    shares = window["limit"].astype(str).value_counts(normalize=True)
    return {name: round(float(share), 4) for name, share in shares.items()}


def top_speed(vehicle: Vehicle, dt_s: float) -> tuple[float, str, str]:
    """(top speed m/s, its status (a key of TOP_SPEED_STATUS), the limit that bound there) of a
    long full-throttle run: the speed at its end, or, for a car without an engine, where its
    battery runs out (a peak on a battery's charge that an engine cannot hold is no top speed)."""
    whole = full_throttle(vehicle, 0.0, REST_S, TOP_SPEED_RUN_S, dt_s)
    has_engine = getattr(vehicle.spec, "engine", None) is not None
    trace = whole if has_engine else before_empty(whole)
    end = trace.iloc[-1]
    window = trace[trace["time_s"] >= end["time_s"] - SETTLED_WINDOW_S]
    status = held(window, battery_settles=has_engine)
    if len(trace) < len(whole) and (status == "still_accelerating" or len(window) < 2):
        # emptied on the way up, or before the car moved: no speed was held (none at all: NaN)
        return float(end["speed_mps"]) if len(window) > 1 else math.nan, "battery_ran_out", str(end["limit"])
    return float(end["speed_mps"]), status, str(end["limit"])


def before_empty(trace):
    """The trace before the battery first reaches its floor (all of it if it never does; its
    first step if it starts there)."""
    empty = np.flatnonzero(trace["limit"].astype(str).to_numpy() == "soc_low")
    return trace.iloc[:max(int(empty[0]), 1)] if empty.size else trace


def held(window, battery_settles: bool) -> str:
    """How the speed at the end of ``window`` is held (a key of TOP_SPEED_STATUS). A battery an
    engine can charge must have stopped running down; an electric car's, its only source, runs
    down all along."""
    time, speed = window["time_s"].to_numpy(), window["speed_mps"].to_numpy()
    acceleration = (speed[-1] - speed[0]) / (time[-1] - time[0]) if time.size > 1 else 0.0
    if acceleration > SETTLED_ACCELERATION_MPS2:
        return "still_accelerating"
    if acceleration < -SETTLED_ACCELERATION_MPS2:
        return "still_slowing"
    if battery_settles and "soc" in window and window["soc"].iloc[0] - window["soc"].iloc[-1] > SETTLED_SOC_FALL:
        return "battery_running_down"
    return "sustained"


def holds(vehicle: Vehicle, speed_mps: float, grade: float, dt_s: float) -> bool:
    """Whether the car holds ``speed_mps`` on ``grade`` for HOLD_S within the EPA tolerance."""
    cycle = DriveCycle("grade", np.array([0.0, HOLD_S]), np.full(2, speed_mps), np.full(2, grade))
    result = simulate(vehicle, cycle, dt_s, trace=False)
    return result.summary.speed_error_max_mps <= EPA_SPEED_TOLERANCE_MPS


def gradeability(vehicle: Vehicle, speed_mps: float, dt_s: float) -> tuple[float, bool]:
    """(the steepest grade (rise/run) held at ``speed_mps``, by bisection; whether that is only a
    lower bound, the steepest grade searched being held). NaN if not even the flat is held (a
    car slower than that has no gradeability there: 0 % had read as a figure)."""
    low, high = GRADE_BRACKET
    if not holds(vehicle, speed_mps, low, dt_s):
        return math.nan, False
    if holds(vehicle, speed_mps, high, dt_s):
        return high, True
    while high - low > GRADE_RESOLUTION:
        middle = 0.5 * (low + high)
        low, high = (middle, high) if holds(vehicle, speed_mps, middle, dt_s) else (low, middle)
    return low, False


def performance(vehicle: Vehicle | str | Path, dt: float | None = None) -> Performance:
    """The full-throttle figures of ``vehicle`` (an object, a shipped name or a file) at step
    ``dt`` (default ``PERFORMANCE_STEP_S``), with the published ones where there are."""
    vehicle, dt = as_vehicle(vehicle), PERFORMANCE_STEP_S if dt is None else check_dt(dt)
    launch = full_throttle(vehicle, 0.0, REST_S, SPRINT_S, dt)
    zero_to_100 = time_to(launch, 100.0 * MPS_PER_KMH, REST_S)
    figures = {"zero_to_60_mph_s": time_to(launch, 60.0 * MPS_PER_MPH, REST_S), "zero_to_100_kmh_s": zero_to_100,
               "passing_50_to_70_mph_s": sprint(vehicle, "passing_50_to_70_mph_s", dt)}
    top, top_status, top_limit = top_speed(vehicle, dt)
    figures["top_speed_kmh"] = top / MPS_PER_KMH
    grade, grade_lower_bound = gradeability(vehicle, 55.0 * MPS_PER_MPH, dt)
    figures["gradeability_55_mph_percent"] = 100.0 * grade
    return Performance(
        vehicle=vehicle.name, dt_s=dt, **figures, top_speed_status=top_status, top_speed_limit=top_limit,
        gradeability_55_mph_lower_bound=grade_lower_bound,
        launch_limits=limit_shares(launch, REST_S, REST_S + (zero_to_100 if zero_to_100 == zero_to_100 else SPRINT_S)),
        published=tuple(published_comparison(vehicle, figures, dt)))


def published_comparison(vehicle: Vehicle, figures: dict[str, float], dt_s: float) -> list[dict]:
    """Each published figure of this vehicle beside the model's, with the error in per cent. A
    road test of a car at another mass than the file's is run again at that mass: at its
    central estimate (the error) and at its ends (the range the uncertain load spans)."""
    rows = []
    for field, test in PUBLISHED.get(vehicle.name, {}).items():
        if test.mass_kg is None:
            mass_kg, model, low, high = vehicle.spec.chassis.mass_kg, figures[field], math.nan, math.nan
        else:
            low, model, high = (sprint(variant(vehicle, {"chassis.mass_kg": m}, 0), field, dt_s) for m in test.mass_kg)
            mass_kg = test.mass_kg[1]
        rows.append({"vehicle": vehicle.name, "figure": FIGURES[field][0], "model_s": model, "published_s": test.value,
                     "error_percent": 100.0 * (model / test.value - 1.0), "mass_kg": mass_kg,
                     "error_percent_lightest": 100.0 * (low / test.value - 1.0),
                     "error_percent_heaviest": 100.0 * (high / test.value - 1.0),
                     "mass_basis": test.mass_source or "the vehicle file's", "source": test.source})
    return rows


def performance_table(figures: Performance) -> str:
    """The figures as aligned text, with the published ones where there are."""
    notes = figure_notes(figures)
    rows = [("vehicle", figures.vehicle), ("time step", f"{figures.dt_s:g} s")]
    rows += [(label, figure_text(getattr(figures, field), unit, field) + notes.get(field, ""))
             for field, (label, unit) in FIGURES.items()]
    rows.append(("0-100 km/h, time at each limit", ", ".join(f"{k} {100 * v:.0f} %"
                                                             for k, v in figures.launch_limits.items() if v >= 0.005)))
    rows += [(f"published {row['figure']}", published_text(row)) for row in figures.published]
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{width}}  {v}" for k, v in rows)


def figure_notes(figures: Performance) -> dict[str, str]:
    """What the table says beside a figure (by field): the limit at top speed, and that a figure is a bound."""
    notes = {"top_speed_kmh": f" ({top_speed_note(figures)})"}
    if figures.gradeability_55_mph_lower_bound:
        notes["gradeability_55_mph_percent"] = " (held on the steepest grade searched: a lower bound)"
    return notes


def top_speed_note(figures: Performance) -> str:
    """The limit that bound at top speed, and, where the speed was not sustained, what bound it is."""
    status = TOP_SPEED_STATUS[figures.top_speed_status]
    return figures.top_speed_limit + (f"; {status}" if status else "")


def figure_text(value: float, unit: str, field: str) -> str:
    """A figure and its unit; one not reached (NaN) says so, a sprint's within how long it ran (a car that
    takes longer may still hold a higher top speed)."""
    if value == value:
        return f"{value:.2f} {unit}"
    return f"not reached in {SPRINT_S:g} s" if field in SPRINTS else "not reached"


def published_text(row: dict) -> str:
    """One published figure beside the model's, in a line."""
    if row["model_s"] != row["model_s"]:
        return f"{row['published_s']:g} s (the model does not reach it in {SPRINT_S:g} s): {row['source']}"
    text = f"{row['published_s']:g} s (model {row['model_s']:.2f} s, {row['error_percent']:+.1f} %"
    low, high = row["error_percent_lightest"], row["error_percent_heaviest"]
    if low == low:
        text += f" at {row['mass_kg']:.0f} kg, {low:+.1f} to {high:+.1f} % across the tested car's mass"
    return text + f"): {row['source']}"
