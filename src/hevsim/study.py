"""The thesis study, reproduced and validated: both parameter sets on the thesis's cycles
beside the thesis's own figures, the published ones and the physical ceiling; and the real
car's EPA tests, SOC-corrected, against its EPA results."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd
from tqdm import tqdm

from . import batch, calibration, procedures
from .compile_ahead import compile_ahead, groups_by_topology
from .errors import InputError
from .optimality import compare, gap_row, optimisable_hybrids
from .outputs import Output, check_file, check_folder
from .performance import TOP_SPEED_RUN_S, Performance, performance, top_speed_note
from .results import combined_behaviour
from .units import J_PER_KWH
from .vehicles import list_vehicles, load_vehicle

STUDY_CYCLES = ("nycc", "hwfet", "wvu_5peak")
STUDY_VEHICLES = ("thesis", "insight2000")
FLEET_CYCLES = ("udds", "hwfet", "us06")  # every shipped vehicle on these
OPTIMALITY_CYCLES = ("nycc", "udds", "hwfet", "us06", "wvu_5peak")
# The step of the "how far from optimal" table: the dynamic programme's stage, as DynaProg's (a
# tenth of it costs ten times the cells; benchmarks/dp.py and docs/optimal.md give the difference).
OPTIMALITY_STEP_S = 1.0
# The thesis's Tables 4.2, 4.3 and 5.1 (it gives no HWFET figures). Its "3.42 L/100 km, 82 mpg"
# uses imperial gallons: 3.42 L/100 km is 68.8 US mpg.
THESIS = {"nycc": {"fuel_l": 0.06464, "l_per_100km": 3.42, "regen_kwh": 0.3992, "consumed_kwh": 0.2968},
          "wvu_5peak": {"fuel_l": 0.09908, "regen_kwh": 0.5994, "consumed_kwh": 0.7934}}
# The "published" figures the thesis compares with (its Tables 4.1 and 4.3).
PUBLISHED = {"nycc": {"l_per_100km": 3.9, "mpg_us": 60.0, "regen_kwh": 0.2425, "consumed_kwh": 0.2960}}
# The fuel-economy ceiling of a 1000 kg Insight (its backward-facing wheel energy on the trace) at 39.6 % engine efficiency, no regeneration.
CEILING_MPG = {"nycc": 86.0, "udds": 118.0, "hwfet": 129.0, "wvu_5peak": 192.0}


@dataclass(frozen=True)
class Study:
    thesis_table: pd.DataFrame
    validation_table: pd.DataFrame
    knob_table: pd.DataFrame
    fleet_table: pd.DataFrame
    performance_table: pd.DataFrame
    published_performance_table: pd.DataFrame
    optimality_table: pd.DataFrame
    behaviour_table: pd.DataFrame
    tests: dict          # name -> procedures.Test, for the plots


def run_study(dt: float | None = None, progress: bool | None = None) -> Study:
    """The study's runs; ``progress``: a bar on stderr (default: only on a terminal), a tick for
    each run or table row, so that none of the study's minutes passes silent."""
    tests, rows = {}, []
    jobs = [(vehicle, cycle) for vehicle in STUDY_VEHICLES for cycle in STUDY_CYCLES]
    vehicles = list_vehicles()
    hybrids = optimisable_hybrids(vehicles)
    fleet_jobs = [(name, cycle) for name in vehicles for cycle in FLEET_CYCLES]
    optimality_jobs = [(name, cycle) for name in hybrids for cycle in OPTIMALITY_CYCLES]
    ticks = 1 + len(jobs) + 1 + len(fleet_jobs) + len(vehicles) + len(optimality_jobs)
    with tqdm(total=ticks, unit="run", desc="hevsim study", disable=hidden_unless(progress), leave=False) as bar:
        bar.set_postfix_str("compiling on every core")
        compile_ahead(groups_by_topology(vehicles, hybrids))
        bar.update()
        bar.set_postfix_str("the thesis's cycles")
        for vehicle_name, cycle in jobs:
            test = procedures.single_cycle(load_vehicle(vehicle_name), cycle, dt)
            tests[f"{vehicle_name}_{cycle}"] = test
            rows.append(thesis_row(vehicle_name, cycle, test))
            bar.update()
        bar.set_postfix_str("EPA tests and the knob spread")
        validation, knobs, epa_tests = validate(dt)
        bar.update()
        tests.update(epa_tests)
        bar.set_postfix_str("every vehicle on " + ", ".join(FLEET_CYCLES))
        fleet = []
        for name, cycle in fleet_jobs:
            key = f"{name}_{cycle}"
            tests[key] = tests.get(key) or procedures.single_cycle(name, cycle, dt)  # the thesis study ran some
            fleet.append(fleet_row(name, tests[key]))
            bar.update()
        bar.set_postfix_str("performance")
        figures = []
        for name in vehicles:
            figures.append(performance(name))
            bar.update()
        bar.set_postfix_str("how far from optimal")
        optimality = []
        for name, cycle in optimality_jobs:
            optimality.append(gap_row(name, cycle, compare(name, cycle, OPTIMALITY_STEP_S)))
            bar.update()
    return Study(pd.DataFrame(rows), pd.DataFrame(validation), pd.DataFrame(knobs), pd.DataFrame(fleet),
                 pd.DataFrame([performance_row(f) for f in figures]),
                 pd.DataFrame([row for f in figures for row in f.published]), pd.DataFrame(optimality),
                 behaviour_table({test: tests[f"insight2000_{test}"] for test in BEHAVIOUR_TESTS}), tests)


def hidden_unless(progress: bool | None) -> bool | None:
    """tqdm's ``disable`` for ``progress``: None (its default) shows the bar only on a terminal."""
    return None if progress is None else not progress


def fleet_row(vehicle: str, test: procedures.Test) -> dict:
    """One vehicle on one cycle: fuel (SOC-corrected where the battery is charge-sustaining) and
    the battery's net energy, both per distance."""
    s = test.summary
    return {"vehicle": vehicle, "kind": s.powertrain_kind, "cycle": test.name,
            "L/100 km": test.fuel_l_per_100km_soc_corrected,
            "mpg": test.mpg_us_soc_corrected if test.fuel_l_per_100km_soc_corrected > 0.0 else None,  # not infinity
            "battery terminal net kWh/100 km": s.battery_net_kwh_per_100km, "wall kWh/100 km": s.wall_kwh_per_100km,
            "SOC correction": test.correction.method.replace("_", " "), "trace followed": s.trace_followed}


def performance_row(f: Performance) -> dict:
    return {"vehicle": f.vehicle, "0-60 mph s": f.zero_to_60_mph_s, "0-100 km/h s": f.zero_to_100_kmh_s,
            "50-70 mph s": f.passing_50_to_70_mph_s, "top speed km/h": f.top_speed_kmh,
            "bound at top speed": top_speed_note(f), "grade at 55 mph %": f.gradeability_55_mph_percent}


def kwh(joules: float) -> float:
    return joules / J_PER_KWH


def thesis_row(vehicle: str, cycle: str, test: procedures.Test) -> dict:
    s = test.summary
    thesis, published = THESIS.get(cycle, {}), PUBLISHED.get(cycle, {})
    return {
        "vehicle": vehicle, "cycle": cycle, "distance_km": s.distance_m / 1000, "fuel_l": s.fuel_l,
        "fuel_l_per_100km": s.fuel_l_per_100km, "mpg_us": s.mpg_us,
        "mpg_us_soc_corrected": test.mpg_us_soc_corrected,
        "regen_braking_kwh": kwh(s.energy_regen_braking_j), "charge_engine_kwh": kwh(s.energy_charge_engine_j),
        "consumed_kwh": kwh(s.energy_consumed_j), "wheel_braking_kwh": kwh(s.wheel_energy_braking_j),
        "soc_start": s.soc_start, "soc_end": s.soc_end, "trace_followed": s.trace_followed,
        "thesis_fuel_l": thesis.get("fuel_l"), "thesis_l_per_100km": thesis.get("l_per_100km"),
        "thesis_regen_kwh": thesis.get("regen_kwh"), "thesis_consumed_kwh": thesis.get("consumed_kwh"),
        "published_l_per_100km": published.get("l_per_100km"), "published_mpg_us": published.get("mpg_us"),
        "published_regen_kwh": published.get("regen_kwh"), "published_consumed_kwh": published.get("consumed_kwh"),
        "ceiling_mpg_us": CEILING_MPG.get(cycle),
    }


# The Insight's uncertain single knobs, each with its plausible range and where that range comes
# from (vehicles/data/SOURCES.md). Nothing shipped is fitted.
KNOBS = (
    ("chassis.rolling_resistance_coefficient", 0.0054, 0.009,
     "ADVISOR WH_INSIGHT: 0.0054 its low-rolling-resistance estimate, 0.009 the small-car tyre it starts from"),
    ("chassis.axle_loss_torque_per_kg_nm", 0.002, 0.008,
     "ADVISOR WH_INSIGHT: 0.004 N·m/kg, its generic small car's (WH_SMCAR) bearing and brake drag; half to twice it"),
    ("chassis.mass_kg", 974.0, 1000.0,
     "curb 838 kg (no A/C, technofile.com) + EPA's 300 lb load; 1000 kg ADVISOR INSIGHT_defaults_in"),
    ("chassis.drag_coefficient", 0.25, 0.29,
     "0.25 ADVISOR VEH_INSIGHT, moto123.com, new-cars.com; 0.29 everything2.com"),
    ("accessory.electrical_load_w", 200.0, 700.0,
     "200 W ADVISOR ACC_INSIGHT (NREL test data); 700 W ADVISOR ACC_HYBRID, its generic hybrid load"),
)
EPA_TARGETS = {"ftp75": calibration.EPA_FTP_RAW_MPG, "hwfet_epa": calibration.EPA_HWFET_RAW_MPG}
# The figures read at each end of a knob's range: city and highway SOC-corrected, highway raw.
EPA_TESTS = calibration.checked_targets([
    ("ftp75", calibration.EPA_FTP_RAW_MPG, calibration.EPA_FTP_ROUNDING_MPG),
    ("hwfet_epa", calibration.EPA_HWFET_RAW_MPG, calibration.EPA_HWFET_ROUNDING_MPG),
    ("hwfet_epa", calibration.EPA_HWFET_RAW_MPG, 1.0, "mpg_us")])


def validate(dt: float | None) -> tuple[list[dict], list[dict], dict]:
    """insight2000, nothing fitted, on the EPA tests beside the real car's results; and for each
    uncertain knob, the value matching the highway test and the city test it then predicts."""
    shipped = load_vehicle("insight2000")
    runs = {"ftp75": procedures.ftp75(shipped, dt),
            "ftp75_always_warm": procedures.ftp75(shipped, dt, warm_up_model=False),
            "hwfet_epa": procedures.hwfet_epa(shipped, dt)}
    rows = [epa_row(name, test) for name, test in runs.items()]
    knobs = [knob_row(shipped, *knob, dt) for knob in KNOBS]
    return rows, knobs, {f"insight2000_{k}": v for k, v in runs.items()}


def epa_row(name: str, test: procedures.Test) -> dict:
    """A test's raw and SOC-corrected figures beside the EPA's raw result, and the error."""
    epa = EPA_TARGETS[name.removesuffix("_always_warm")]
    return {"test": name, "role": "predicted, engine always warm" if name.endswith("_always_warm") else "predicted",
            "mpg_us_raw": test.mpg_us, "mpg_us_soc_corrected": test.mpg_us_soc_corrected, "epa_raw_mpg_us": epa,
            "error_percent": 100 * (test.mpg_us_soc_corrected / epa - 1), "soc_correction": test.correction.method,
            "repetitions": test.correction.repetitions}


def knob_row(vehicle, path: str, low: float, high: float, source: str, dt: float | None) -> dict:
    """One knob: its shipped value and plausible range, the SOC-corrected EPA figures at each end of
    the range, the value at which the highway test reads the EPA's 89.7 mpg and the city test then."""
    match = calibration.calibrate(vehicle, [path], [calibration.Target(
        "hwfet_epa", calibration.EPA_HWFET_RAW_MPG, calibration.EPA_HWFET_ROUNDING_MPG)], dt)
    ends = {end: calibration.figures(calibration.varied(vehicle, (path,), [value]), EPA_TESTS, dt)
            for end, value in (("low", low), ("high", high))}
    city = calibration.figures(match.vehicle, EPA_TESTS[:1], dt)[0]
    return {"knob": path, "shipped": batch.own_value(vehicle, path), "plausible_low": low,
            "plausible_high": high, "range_source": source,
            "hwfet_at_low": ends["low"][1], "hwfet_at_high": ends["high"][1],
            "hwfet_raw_at_low": ends["low"][2], "hwfet_raw_at_high": ends["high"][2],
            "ftp75_at_low": ends["low"][0], "ftp75_at_high": ends["high"][0],
            "value_matching_hwfet": match.value(path),
            "within_plausible_range": bool(low <= match.value(path) <= high),
            "ftp75_predicted_then": city, "ftp75_error_percent": 100 * (city / calibration.EPA_FTP_RAW_MPG - 1)}


def knob_spread(knobs: pd.DataFrame) -> tuple[float, float]:
    """The lowest and highest city prediction among the knobs that each match the highway test."""
    return float(knobs["ftp75_predicted_then"].min()), float(knobs["ftp75_predicted_then"].max())


HEVSIM_COLUMNS = {"vehicle": "vehicle", "cycle": "cycle", "fuel_l": "fuel L", "fuel_l_per_100km": "L/100 km raw",
                  "mpg_us": "mpg raw", "mpg_us_soc_corrected": "mpg SOC-corr.", "regen_braking_kwh": "regen kWh",
                  "charge_engine_kwh": "engine charge kWh", "consumed_kwh": "consumed kWh",
                  "wheel_braking_kwh": "wheel braking kWh", "soc_start": "SOC start", "soc_end": "SOC end",
                  "trace_followed": "trace followed"}
COMPARISON_COLUMNS = {"vehicle": "vehicle", "cycle": "cycle", "fuel_l": "fuel L", "thesis_fuel_l": "thesis fuel L",
                      "fuel_l_per_100km": "L/100 km raw", "thesis_l_per_100km": "thesis L/100 km",
                      "published_l_per_100km": "published L/100 km", "regen_braking_kwh": "regen kWh",
                      "thesis_regen_kwh": "thesis regen kWh", "published_regen_kwh": "published regen kWh",
                      "consumed_kwh": "consumed kWh", "thesis_consumed_kwh": "thesis consumed kWh",
                      "published_consumed_kwh": "published consumed kWh", "mpg_us_soc_corrected": "mpg SOC-corr.",
                      "published_mpg_us": "published mpg", "ceiling_mpg_us": "ceiling mpg"}


PUBLISHED_PERFORMANCE_COLUMNS = {
    "vehicle": "vehicle", "figure": "figure", "model_s": "model s", "published_s": "published s",
    "error_percent": "error %", "mass_kg": "mass kg", "error_percent_lightest": "error % lightest",
    "error_percent_heaviest": "error % heaviest", "mass_basis": "mass", "source": "source"}


def table(frame: pd.DataFrame, columns: dict | None = None) -> str:
    """A Markdown table, 4 significant figures, '–' where a source gives no figure."""
    if columns:
        frame = frame[list(columns)].rename(columns=columns)
    frame = frame.astype(object).where(frame.notna(), None)
    return frame.to_markdown(index=False, floatfmt=".4g", missingval="–")


def markdown(study: Study) -> str:
    return "\n\n".join([
        "# hevsim thesis study",
        "## The thesis's study: both parameter sets on its cycles",
        "Energies at the battery terminals: `regen` is recovered from braking, `engine charge` is charging by "
        "the engine through the generator, `consumed` is assist plus accessories. Raw figures start at SOC 0.6; "
        "`mpg SOC-corr.` is charge-sustaining (SAE J1711-style).",
        table(study.thesis_table, HEVSIM_COLUMNS),
        "## Beside the thesis, the published figures it quotes, and the physical ceiling",
        "The thesis's 0.3992 kWh regenerated on NYCC exceeds all the braking energy at the wheels of that cycle "
        "(`wheel braking kWh` above), and its WVU 5-peak fuel (0.099 L, about 0.35 kWh at the shaft) plus its net "
        "battery energy cannot supply that cycle's wheel energy: its figures break energy conservation "
        "(docs/departures.md, #12). hevsim shows them, never tuned to them. The ceiling is the fuel economy "
        "of a 1000 kg Insight at the engine's best efficiency with no regeneration, from its backward-facing "
        "wheel energy on the trace. hevsim's fuel here is raw, from SOC 0.6, as the thesis's is; only `mpg "
        "SOC-corr.` is charge-sustaining, and only it compares with the real car's. hevsim's `consumed` is the "
        "battery's energy for assist and the accessories (insight2000's 200 W), the thesis's its motor's.",
        table(study.thesis_table, COMPARISON_COLUMNS),
        "## The real car: insight2000 on the EPA tests",
        "SOC-corrected fuel economy against the 2000 Insight's EPA raw results (61/70 mpg label ÷ 0.90/0.78). "
        "Nothing in the vehicle file is fitted to them: both tests are predictions.",
        table(study.validation_table),
        "## How far the prediction moves with each uncertain knob",
        knob_text(study.knob_table),
        table(study.knob_table),
        "## Every shipped vehicle on UDDS, HWFET and US06",
        "Fuel SOC-corrected where the battery is charge-sustaining (`SOC correction`; a plug-in's is then its "
        "charge-sustaining figure, and `hevsim.plugin.plugin_test` gives its SAE J1711 charge-depleting and "
        "weighted figures); the battery's net energy at its terminals and the wall energy to recharge it, for the "
        "raw run from the vehicle's own initial SOC (a plug-in's: from full, charge-depleting).",
        table(study.fleet_table),
        "## Full-throttle performance, every shipped vehicle",
        "From the same model at full throttle (`hevsim perf`, docs/performance.md): the driver asks for more than "
        "the car can give and the loop finds the fastest speed it can deliver at every step. Top speed: the speed "
        f"held at the end of a {TOP_SPEED_RUN_S:,.0f} s run, the battery's charge no longer falling (a "
        "battery-electric car's, until it runs out). Gradeability: the steepest grade held at 55 mph for 60 s.",
        table(study.performance_table),
        "Against published road tests, each at the mass of the car that was tested (a road test carries a driver, "
        "not the EPA's 136 kg load), with the error at the lightest and heaviest plausible load:",
        table(study.published_performance_table, PUBLISHED_PERFORMANCE_COLUMNS),
        "## How far from optimal",
        f"Each hybrid's own strategy beside adaptive ECMS, ECMS with its factor shot for charge balance, and the "
        f"dynamic programme's optimum of the same model (docs/optimal.md), in the driver's gears, at a "
        f"{OPTIMALITY_STEP_S:g} s step; each run's fuel brought back to its initial SOC at the optimum's own price "
        "of charge on that cycle (the DP's co-state). Where the trace asks more than the car has (`DP steps beyond "
        "the car`), the DP costs those steps at the most the car can give and plans again on the speed its replay "
        "drove, falling behind and catching up: such a row compares runs that did not all drive the trace (`every "
        "trace followed`). These figures are priced at the DP's co-state, not corrected by SAE J1711's "
        "repetitions as in the tables above, so the own strategy's L/100 km differs from its `mpg SOC-corr.` "
        "there. A gap below zero is within the DP's own error (its grids, up to 0.5 %: docs/optimal.md), or, "
        "where tuned ECMS finds no factor that balances the charge (the run warns), the price of the SOC by "
        "which it ends away from its start.",
        table(study.optimality_table),
        "## How the Insight drives",
        behaviour_text(study.behaviour_table),
        table(study.behaviour_table),
    ]) + "\n"


# What the published descriptions of the 2000 Insight lead one to expect of its behaviour, and
# where each says so; qualitative where the source is.
PRESS_KIT = "Honda press kit, IMA System Operation (insightman.com/pk_art/pk_art-09.htm)"
PRESS_KIT_IDLE_STOP = "Honda press kit, Idle-Stop Feature (insightman.com/pk_ima/pk_ima-09.htm)"
OWNERS_MANUAL = "Honda Insight owner's manual, Acceleration / Assist Mode"
ADVISOR_HELP = "ADVISOR's Honda Insight help (advisor_docs/honda_insight.md)"
BEHAVIOUR_TESTS = ("hwfet_epa", "ftp75")
BEHAVIOUR_EXPECTED = {
    "assist, % of time": ("under acceleration and heavy load only: a small share, least on the highway",
                          f"{PRESS_KIT}; {OWNERS_MANUAL}"),
    "engine alone (drive, charge), % of time": ("most of the highway time: steady cruising is the engine's alone",
                                                PRESS_KIT),
    "charging by the engine, % of time": ("a part of the engine-alone time: the machine is also the alternator",
                                          ADVISOR_HELP),
    "regen, % of time": ("on deceleration and braking", PRESS_KIT),
    "engine stopped, % of time at rest": ("most of it, once the engine is warm and the battery charged enough",
                                          f"{PRESS_KIT_IDLE_STOP}; {ADVISOR_HELP}"),
    "engine off while moving, % of time": ("decelerating below 10 mph only", ADVISOR_HELP),
    "wheel energy in assist, %": ("a minority: cruising's is the engine's alone", PRESS_KIT),
    "mean assist torque, N·m": ("around 10 N·m", ADVISOR_HELP),
    "taken by the powertrain, % of braking energy at the wheels": (
        "most of it above 10 mph (the machine regenerating); friction brakes alone below", ADVISOR_HELP),
    "battery charging from braking, %": ("most: electricity is generated primarily by regenerative braking",
                                             "Honda press kit, IMA (insightman.com/pk_intro/pk_intro-03.htm)"),
    "battery kWh out": ("small, about what comes in: the pack sustains its own charge", PRESS_KIT),
    "battery kWh in": ("small, about what goes out", PRESS_KIT),
    "engine starts": ("at most one per stop (the restart to drive away), none before the engine is warm",
                      f"{PRESS_KIT_IDLE_STOP}; {ADVISOR_HELP}"),
    "stops in the cycle": ("(the cycle's)", "the trace"),
}
BEHAVIOUR_GEARS = {"gear 1, % of time": ("(time at rest included: first gear, clutch open); no assist in it",
                                         ADVISOR_HELP),
                   "gear 5, % of time": ("most of the highway time: the EPA's speed-based shift schedule",
                                         ADVISOR_HELP)}


def behaviour_figures(test: procedures.Test) -> dict[str, float]:
    """The behaviour table's figures of one test, its raw phases taken as one: shares in %,
    energies in kWh; those read from the traces (time at rest, assist torque, stops) NaN without one."""
    summaries = [r.summary for r in test.raw]
    b = combined_behaviour(summaries)
    t, nan = b.time_share, float("nan")
    traces = [r.trace for r in test.raw if r.trace is not None]
    frame = pd.concat(traces) if len(traces) == len(test.raw) else None
    figures = {
        "assist, % of time": 100 * t["assist"],
        "engine alone (drive, charge), % of time": 100 * (t["drive"] + t["charge"]),
        "charging by the engine, % of time": 100 * t["charge"], "regen, % of time": 100 * t["regen"],
        "engine stopped, % of time at rest": nan if frame is None else 100 * rest_with_engine_stopped(frame),
        "engine off while moving, % of time": 100 * t["engine_off"],
        "wheel energy in assist, %": 100 * b.traction_share["assist"],
        "mean assist torque, N·m": nan if frame is None else mean_in_mode(frame, "motor_torque_nm", "assist"),
        # the rest of the braking energy goes into the friction brakes (in regen steps too)
        "taken by the powertrain, % of braking energy at the wheels": 100 * (
            1.0 - sum(s.energy_balance_j["friction_brake_loss_j"] for s in summaries)
            / sum(sum(s.behaviour.braking_in_mode_j.values()) for s in summaries)),
        "battery charging from braking, %": 100 * sum(s.energy_regen_braking_j for s in summaries)
        / (b.battery_in_kwh * J_PER_KWH),
        "battery kWh out": b.battery_out_kwh, "battery kWh in": b.battery_in_kwh, "engine starts": b.engine_starts,
        "stops in the cycle": nan if frame is None else stops(frame)}
    figures.update({f"gear {g}, % of time": 100 * share for g, share in b.gear_share.items()})
    return figures


def rest_with_engine_stopped(trace: pd.DataFrame) -> float:
    """The share of the steps spent at rest (the car and the trace standing) in idle stop."""
    rest = (trace["speed_mps"] == 0.0) & (trace["speed_desired_mps"] == 0.0)
    return float((trace["mode"][rest] == "idle_stop").mean())


def mean_in_mode(trace: pd.DataFrame, column: str, mode: str) -> float:
    """A column's mean over the steps in ``mode`` (steps are of equal length)."""
    return float(trace[column][trace["mode"] == mode].mean())


def stops(trace: pd.DataFrame) -> int:
    """How often the trace comes to rest from moving."""
    moving = trace["speed_desired_mps"].to_numpy() > 0.0
    return int((moving[:-1] & ~moving[1:]).sum())


def behaviour_table(tests: dict[str, procedures.Test]) -> pd.DataFrame:
    """insight2000's behaviour on each test beside what the published descriptions lead one to
    expect, and their sources."""
    measured = {name: behaviour_figures(test) for name, test in tests.items()}
    expected = {**BEHAVIOUR_EXPECTED, **{k: BEHAVIOUR_GEARS.get(k, ("", "")) for k in measured[BEHAVIOUR_TESTS[0]]
                                         if k.startswith("gear ")}}
    return pd.DataFrame([{"figure": figure, **{name: m[figure] for name, m in measured.items()},
                          "expected": what, "source": source} for figure, (what, source) in expected.items()])


def behaviour_text(behaviour: pd.DataFrame) -> str:
    """What the behaviour table says, and where the model departs from the descriptions."""
    row = behaviour.set_index("figure")

    def figure(name: str, test: str = "hwfet_epa") -> float:
        return float(row.loc[name, test])

    return (
        "insight2000 on the raw EPA tests (FTP-75: its four phases taken as one), in the model's own modes "
        "(`Summary.behaviour`, printed by `hevsim run` for every vehicle). Time at rest counts in first gear, the "
        "clutch open. The machine assists only while the car accelerates or climbs: on the highway test it "
        f"assists {figure('assist, % of time'):.0f} % of the time and drives on the engine alone "
        f"{figure('engine alone (drive, charge), % of time'):.0f} %. Where the model departs from the "
        f"descriptions: the highway's long, gentle accelerations put {figure('wheel energy in assist, %'):.0f} % "
        "of its wheel energy in assist, and the engine charges the pack on "
        f"{figure('charging by the engine, % of time'):.0f} % of its time, under a charge rule no source gives "
        "(a hevsim choice, docs/honda_ima.md): braking gives only "
        f"{figure('battery charging from braking, %'):.0f} % of the battery's charge there "
        f"({figure('battery charging from braking, %', 'ftp75'):.0f} % on FTP-75, as described). "
        f"Its assist averages {figure('mean assist torque, N·m'):.1f} N·m on the highway and "
        f"{figure('mean assist torque, N·m', 'ftp75'):.1f} N·m on FTP-75, below ADVISOR's \"around 10 N·m\"; "
        "there is none in first gear, by rule. "
        f"The engine stops for {figure('engine stopped, % of time at rest', 'ftp75'):.0f} % of FTP-75's time at "
        "rest, never before it is warm; the powertrain takes "
        f"{figure('taken by the powertrain, % of braking energy at the wheels', 'ftp75'):.0f} % of FTP-75's braking "
        "energy (the machine regenerating, the engine's drag), the friction brakes the rest, alone below 10 mph.")


def knob_text(knobs: pd.DataFrame) -> str:
    """What the knob table says: the spread of the city predictions is the model's uncertainty."""
    low, high = knob_spread(knobs)
    below, above = (100 * (mpg / calibration.EPA_FTP_RAW_MPG - 1) for mpg in (low, high))
    return (f"Each knob alone, across its plausible range (`range_source`), moves both tests; set to the value at "
            f"which the highway test reads the EPA's {calibration.EPA_HWFET_RAW_MPG} mpg (`value_matching_hwfet`, "
            f"found by hevsim.calibration; `within_plausible_range` says whether it is), it predicts a city test of "
            f"{low:.1f} to {high:.1f} mpg against the EPA's {calibration.EPA_FTP_RAW_MPG}. That spread, "
            f"{below:+.1f} % to {above:+.1f} %, "
            "is the model's honest uncertainty on the city test once the highway test is matched by one knob: which "
            "knob is wrong, the data cannot tell. Where a SOC-corrected figure at a range's end is far from the raw "
            "one (`hwfet_raw_at_…`), the car drew net energy from its battery at any SOC there, and SAE J1711's "
            "correction, its slope held to 5 J of fuel per J of battery energy, priced that energy as fuel.")


# The report's tables, in the order ``write_report`` writes them, and its folder of plots: known
# before the study runs, so that a folder whose entries the report cannot replace is told at once.
REPORT_TABLES = ("study.md", "thesis_study.csv", "validation.csv", "knob_spread.csv", "performance.csv", "fleet.csv",
                 "optimality.csv", "behaviour.csv")
PLOTS = "plots"


def check_report_folder(out: Output, force: bool) -> None:
    """``out`` a report folder (``outputs.check_folder``) in which, with ``force``, each of the
    report's files can replace what is there: a folder named like one of its tables or plots, or
    a file named like its folder of plots, had stopped the report only once the study had run."""
    check_folder(out, force)
    if not out.path.is_dir():
        return  # new: nothing in it to replace
    for name in REPORT_TABLES:
        check_file(Output(out.option, out.path / name), force)
    plots = out.path / PLOTS
    if plots.exists() and not plots.is_dir():
        raise InputError(plots, out.option, "a folder for the plots, not a file")
    for entry in plots.glob("*.png") if plots.is_dir() else ():  # a plot's name is known once its run is
        check_file(Output(out.option, entry), force)


def write_report(study: Study, out: Path, plot, progress: bool | None = None) -> list[Path]:
    """Write the tables (Markdown, CSV) and one PNG per run into ``out``; returns the files.
    ``progress``: a bar on stderr over the plots (default: only on a terminal)."""
    out.mkdir(parents=True, exist_ok=True)
    (out / PLOTS).mkdir(exist_ok=True)
    files = [out / name for name in REPORT_TABLES]
    files[0].write_text(markdown(study), encoding="utf-8")
    study.thesis_table.to_csv(files[1], index=False)
    study.validation_table.to_csv(files[2], index=False)
    study.knob_table.to_csv(files[3], index=False)
    study.performance_table.to_csv(files[4], index=False)
    study.fleet_table.to_csv(files[5], index=False)
    study.optimality_table.to_csv(files[6], index=False)
    study.behaviour_table.to_csv(files[7], index=False)
    runs = [(name, test, result) for name, test in study.tests.items() for result in test.raw]
    for name, test, result in tqdm(runs, unit="plot", desc="hevsim study plots", disable=hidden_unless(progress),
                                   leave=False):
        path = out / PLOTS / f"{name}{'' if len(test.raw) == 1 else '_' + result.summary.cycle}.png"
        files.append(plot(result, load_vehicle(test.summary.vehicle_name), path))
    return files
