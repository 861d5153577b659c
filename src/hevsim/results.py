"""One result type for every run: the per-step trace, the summary, the energy balance."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, is_dataclass

import numpy as np
import pandas as pd

from .components import vehicle
from .powertrains.declaration import CHASSIS, MAX_GEARS
from .units import J_PER_KWH, L_PER_US_GALLON, M_PER_MILE

# A run "follows the trace" when it leaves the EPA band (±2 mph, ±1 s) for at most this long in all.
FOLLOWED_MAX_TIME_OUTSIDE_BAND_S = 1.0
GEAR_NAMES = tuple(str(g) for g in range(1, MAX_GEARS + 1))  # a Behaviour's, counted from 1


def where(condition, if_true, if_false):
    """``np.where`` for arrays; for one value, a plain conditional (NumPy's costs microseconds)."""
    if isinstance(condition, np.ndarray):
        return np.where(condition, if_true, if_false)
    return if_true if condition else if_false


def divided(numerator, denominator):
    """``numerator / denominator`` of numbers or element-wise, NaN or inf where the denominator
    is zero (every caller replaces those); two numbers without NumPy, whose error state costs
    microseconds."""
    if isinstance(numerator, np.ndarray) or isinstance(denominator, np.ndarray):
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.divide(numerator, denominator)
    return numerator / denominator if denominator != 0.0 else math.nan


def fuel_economy(fuel_l, distance_m):
    """(L/100 km, US mpg) of fuel volumes over distances, of two numbers or element-wise; NaN
    where there is no distance, infinite mpg where no fuel was burnt."""
    l_per_100km = 1e5 * divided(fuel_l, distance_m)
    mpg = divided(distance_m / M_PER_MILE, fuel_l / L_PER_US_GALLON)
    moved = distance_m > 0.0
    return where(moved, l_per_100km, np.nan), where(moved, where(fuel_l > 0.0, mpg, np.inf), np.nan)


@dataclass(frozen=True)
class Behaviour:
    """How a run drove: the share of its time and of its wheel energy in each mode, of its time
    in each gear, the battery's throughput and the engine's starts.

    Traction is the positive energy at the wheels, (F_powertrain − F_friction)·v where positive;
    braking the energy taken from them, by the powertrain and the friction brakes together. A
    share whose whole is zero (no braking at all) is NaN. Gears are counted from 1, their time
    with the clutch open included; a drivetrain without gears has none. The battery's charge, A·h,
    is its current's positive (out) and negative (in) parts integrated: NaN for a battery
    modelled at constant efficiency, which has no current, and without a battery; its energy,
    kWh, is at its terminals. An engine start is a step that ends with the engine running and
    began with it stopped; an engine that never stops (no stop-start) has none."""

    time_share: dict[str, float]          # of the run's time, per mode: sums to 1
    traction_share: dict[str, float]      # of the positive wheel energy, per mode
    braking_share: dict[str, float]       # of the braking energy at the wheels, per mode
    gear_share: dict[str, float]          # of the run's time, per gear
    traction_in_mode_j: dict[str, float]
    braking_in_mode_j: dict[str, float]
    time_in_gear_s: dict[str, float]
    battery_out_ah: float
    battery_in_ah: float
    battery_out_kwh: float
    battery_in_kwh: float
    engine_starts: int


def shares(parts: dict[str, float]) -> dict[str, float]:
    """Each part's share of their sum; NaN where the sum is zero."""
    whole = sum(parts.values())
    if isinstance(whole, np.ndarray):
        with np.errstate(divide="ignore", invalid="ignore"):
            return {k: np.where(whole > 0.0, v / whole, np.nan) for k, v in parts.items()}
    return {k: v / whole if whole > 0.0 else float("nan") for k, v in parts.items()}


def positive(value) -> bool:
    """Whether a number is above zero; of an array (a batch's runs), whether any element is."""
    return bool(np.any(value > 0.0)) if isinstance(value, np.ndarray) else value > 0.0


def fsum(values) -> float:
    """The exact sum of numbers (``math.fsum``); of arrays (a batch's runs), element by element,
    exactly too: a batch's variant then sums as its run does, whatever the chunk it is in
    (NumPy's sum had differed in the last bit between a chunk of 3 variants and one of 7)."""
    values = list(values)
    if isinstance(values[0], np.ndarray):
        return np.array([math.fsum(run) for run in zip(*values, strict=True)])
    return math.fsum(values)


def count(value):
    """A whole number counted as a float (a run's engine starts): an int, or an int array."""
    return np.rint(value).astype(np.int64) if isinstance(value, np.ndarray) else round(value)


def behaviour(time_in_mode_s: dict[str, float], traction_in_mode_j: dict[str, float],
              braking_in_mode_j: dict[str, float], time_in_gear_s: dict[str, float], battery_out_ah: float,
              battery_in_ah: float, battery_out_j: float, battery_in_j: float, engine_starts: int) -> Behaviour:
    """The Behaviour of one run, or of several, from their summed times (s), energies (J),
    charges (A·h) and starts."""
    return Behaviour(
        time_share=shares(time_in_mode_s), traction_share=shares(traction_in_mode_j),
        braking_share=shares(braking_in_mode_j), gear_share=shares(time_in_gear_s) if time_in_gear_s else {},
        traction_in_mode_j=traction_in_mode_j, braking_in_mode_j=braking_in_mode_j, time_in_gear_s=time_in_gear_s,
        battery_out_ah=battery_out_ah, battery_in_ah=battery_in_ah, battery_out_kwh=battery_out_j / J_PER_KWH,
        battery_in_kwh=battery_in_j / J_PER_KWH, engine_starts=count(engine_starts))


def combined_behaviour(summaries) -> Behaviour:
    """The Behaviour of several runs of one vehicle taken as one (a test's phases)."""
    b = [s.behaviour for s in summaries]

    def summed(parts: list[dict[str, float]]) -> dict[str, float]:
        return {k: sum(p[k] for p in parts) for k in parts[0]}

    return behaviour(summed([s.time_in_mode_s for s in summaries]), summed([x.traction_in_mode_j for x in b]),
                     summed([x.braking_in_mode_j for x in b]), summed([x.time_in_gear_s for x in b]),
                     sum(x.battery_out_ah for x in b), sum(x.battery_in_ah for x in b),
                     J_PER_KWH * sum(x.battery_out_kwh for x in b), J_PER_KWH * sum(x.battery_in_kwh for x in b),
                     sum(x.engine_starts for x in b))


@dataclass(frozen=True)
class Summary:
    """Run totals, SI (energies in J, battery energies at its terminals)."""

    vehicle_name: str
    cycle: str
    dt_s: float
    duration_s: float
    cycle_distance_m: float
    distance_m: float
    fuel_g: float
    fuel_l: float
    fuel_l_per_100km: float
    mpg_us: float
    fuel_energy_j: float
    energy_regen_braking_j: float
    energy_charge_engine_j: float
    energy_consumed_j: float
    energy_assist_j: float                # of the battery's output, the machines' (traction, cranking)
    energy_accessory_j: float             # of the battery's output, the accessories' share
    battery_net_energy_j: float
    soc_start: float
    soc_end: float
    soc_min: float
    soc_max: float
    wheel_energy_positive_j: float
    wheel_energy_braking_j: float
    speed_error_max_mps: float
    speed_error_rms_mps: float
    time_outside_epa_band_s: float
    share_outside_epa_band: float
    trace_followed: bool
    engine_on_s: float
    engine_temperature_start_c: float
    engine_temperature_end_c: float
    cold_engine_extra_fuel_g: float
    time_in_mode_s: dict[str, float]
    behaviour: Behaviour
    energy_balance_j: dict[str, float]
    energy_balance_residual_j: float
    energy_throughput_j: float            # Σ|terms| of the balance: the scale its residual is judged on
    powertrain_kind: str
    battery_net_kwh_per_100km: float      # at the battery terminals; NaN without a traction battery
    battery_net_wh_per_mile: float
    wall_energy_j: float                  # AC energy to recharge the cells' net draw, 0 if none (plug-ins); else NaN
    wall_kwh_per_100km: float
    wall_wh_per_mile: float
    vehicle: dict[str, float] = field(default_factory=dict)
    strategy: str = ""                    # what chose the controls: the vehicle's own, or an optimiser
    optimum: dict[str, float] = field(default_factory=dict)  # what an optimiser found (hevsim.optimal)

    def to_dict(self) -> dict:
        return plain(self)

    def flat(self) -> dict:
        """The fields as one flat dict, nested ones under dotted names (``time_in_mode_s.drive``,
        ``behaviour.time_share.assist``): a row of a batch's DataFrame."""
        row = {}
        flatten_into(row, "", self)
        return row


LEAVES = {float, int, str, bool}  # the common leaves, told apart without is_dataclass's attribute look-up


def flatten_into(row: dict, prefix: str, value) -> None:
    """Each leaf of a dataclass or dict ``value`` into ``row``, under ``prefix`` and its dotted
    path: one walk, no intermediate dicts (a batch makes one row per variant)."""
    items = value.items() if isinstance(value, dict) else ((f.name, getattr(value, f.name)) for f in fields(value))
    for name, inner in items:
        if type(inner) not in LEAVES and (isinstance(inner, dict) or is_dataclass(inner)):
            flatten_into(row, f"{prefix}{name}.", inner)
        else:
            row[prefix + name] = inner


def plain(value):
    """``dataclasses.asdict`` of ``value`` for a summary's fields (numbers, text, dicts, lists,
    dataclasses): the same dicts, without asdict's deep copy of every number, which made a
    batch's summaries take longer than its runs."""
    if isinstance(value, float | int | str):
        return value
    if is_dataclass(value):
        return {f.name: plain(getattr(value, f.name)) for f in fields(value)}
    if isinstance(value, dict):
        return {key: plain(inner) for key, inner in value.items()}
    if isinstance(value, list | tuple):
        return type(value)(plain(inner) for inner in value)
    return value


def per_distance(energy_j, distance_m, prefix: str) -> dict[str, object]:
    """``{prefix}_kwh_per_100km`` and ``{prefix}_wh_per_mile`` of an energy over a distance
    (numbers or arrays); NaN where the car did not move."""
    per_m = where(distance_m > 0.0, divided(energy_j, distance_m), np.nan)
    return {f"{prefix}_kwh_per_100km": per_m * 1e5 / J_PER_KWH, f"{prefix}_wh_per_mile": per_m * M_PER_MILE / 3600.0}


@dataclass(frozen=True, eq=False)
class Result:
    """One run: its summary, and its per-step trace unless the run was asked not to keep one."""

    summary: Summary
    trace: pd.DataFrame | None


def block(totals: np.ndarray, at: int, names) -> dict[str, float]:
    """The run totals the loop keeps side by side from ``at`` (one per mode, per gear), named:
    numbers of one run, or arrays of a batch's (``totals`` a row per total)."""
    values = totals[at:at + len(names)]
    return dict(zip(names, values.tolist() if values.ndim == 1 else values, strict=True))


def summarise(totals: np.ndarray, declaration, *, vehicle_name: str, parameters: np.ndarray, cycle_name: str,
                 dt_s: float, duration_s: float, cycle_distance_m: float, soc_start: float,
                 fuel_density_g_per_l: float, recharge_efficiency: float, coast_down: bool = False,
                 gears: int = 0, strategy: str = "") -> Summary:
    """The Summary of one run on the shared loop, from the totals its declaration names and
    the parameters it ran with; ``gears``: how many its gearbox has; ``strategy``: what chose
    its controls. Given several runs of one vehicle and cycle at once (a batch's: ``totals`` and
    ``parameters`` with a column per run, ``soc_start`` and ``recharge_efficiency`` arrays),
    each field that differs between runs is an array, a run per element.

    ``recharge_efficiency``: cell energy restored per unit of wall (AC) energy, for a vehicle
    charged from the grid; NaN for one that is not. The wall energy, J, restores what the cells
    gave net: E_wall = max(E_cells, 0)/η_recharge (``wall_energy_j``). ``coast_down``: its file gives the road load
    as coast-down coefficients, and the summary does too."""
    t = dict(zip(declaration.totals, totals.tolist() if totals.ndim == 1 else totals, strict=True))
    lay, modes = declaration.layout, declaration.modes
    time_in_mode = block(totals, lay.mode_at, modes)
    traction_in_mode = block(totals, lay.wheel_positive_at, modes)
    braking_in_mode = block(totals, lay.wheel_braking_at, modes)
    distance = t["distance_m"]
    fuel_l = where(t["fuel_g"] > 0.0, t["fuel_g"] / fuel_density_g_per_l, 0.0)
    l_per_100km, mpg = fuel_economy(fuel_l, distance)
    has_engine = bool(declaration.engine_on_modes)
    has_battery = "soc" in declaration.state
    battery_net = t["battery_terminal_out_j"] - t["battery_terminal_in_j"]
    # a topology whose engine can charge while the car brakes declares braking's share of the charge
    regen_j = t.get("regen_to_battery_j", t["battery_in_braking_j"])
    battery_accessory = t["battery_accessory_j"] if has_battery else 0.0
    sources = {"fuel_j": t["fuel_j"], "battery_chemical_j": t["battery_chemical_j"]}
    balance = {**sources, **{term: t[term] for term in declaration.balance_terms}}
    # a run that ends with more in the cells than it began needs no recharge: dividing its stored
    # energy by η would credit more than the cells took in
    wall_j = where(t["battery_chemical_j"] > 0.0, t["battery_chemical_j"], 0.0) / recharge_efficiency
    per_second = 1.0 / duration_s if duration_s > 0 else 0.0
    nan = float("nan")
    if "thermal_model" in declaration.parameters:
        thermal = parameters[declaration.P.THERMAL_MODEL] > 0.0
        temperature_start = where(thermal, parameters[declaration.P.ENGINE_TEMPERATURE_INITIAL_C], nan)
        temperature_end = where(thermal, t["engine_temperature_c_end"], nan)
    else:
        temperature_start = temperature_end = nan
    return Summary(
        vehicle_name=vehicle_name, cycle=cycle_name, dt_s=dt_s, duration_s=duration_s,
        cycle_distance_m=cycle_distance_m, distance_m=distance, fuel_g=t["fuel_g"], fuel_l=fuel_l,
        fuel_l_per_100km=l_per_100km if has_engine else 0.0, mpg_us=mpg if has_engine else nan,
        fuel_energy_j=t["fuel_j"], energy_regen_braking_j=regen_j,
        energy_charge_engine_j=t["battery_terminal_in_j"] - regen_j if has_engine else 0.0,
        energy_consumed_j=t["battery_terminal_out_j"],
        energy_assist_j=t["battery_terminal_out_j"] - battery_accessory, energy_accessory_j=battery_accessory,
        battery_net_energy_j=battery_net,
        soc_start=soc_start if has_battery else nan, soc_end=t.get("soc_end", nan), soc_min=t.get("soc_min", nan),
        soc_max=t.get("soc_max", nan), wheel_energy_positive_j=fsum(traction_in_mode.values()),
        wheel_energy_braking_j=fsum(braking_in_mode.values()),
        speed_error_max_mps=t["speed_error_max_mps"],
        speed_error_rms_mps=(t["speed_error_squared_m2_s"] * per_second) ** 0.5,
        time_outside_epa_band_s=t["time_outside_band_s"], share_outside_epa_band=t["time_outside_band_s"] * per_second,
        trace_followed=t["time_outside_band_s"] <= FOLLOWED_MAX_TIME_OUTSIDE_BAND_S + 1e-9,
        engine_on_s=sum(time_in_mode[m] for m in declaration.engine_on_modes),
        engine_temperature_start_c=temperature_start, engine_temperature_end_c=temperature_end,
        cold_engine_extra_fuel_g=t.get("cold_extra_fuel_g", 0.0),
        time_in_mode_s=time_in_mode,
        behaviour=run_behaviour(t, totals, declaration, parameters, gears, time_in_mode, traction_in_mode,
                                braking_in_mode),
        energy_balance_j=balance,
        energy_balance_residual_j=sum(sources.values()) - sum(balance[term] for term in declaration.balance_terms),
        energy_throughput_j=sum(abs(v) for v in balance.values()), powertrain_kind=declaration.kind,
        **per_distance(battery_net if has_battery else nan, distance, "battery_net"),
        wall_energy_j=wall_j, **per_distance(wall_j, distance, "wall"),
        vehicle=road_load(parameters, coast_down), strategy=strategy)


def run_behaviour(t: dict[str, float], totals: np.ndarray, declaration, parameters: np.ndarray, gears: int,
                  time_in_mode_s: dict[str, float], traction_in_mode_j: dict[str, float],
                  braking_in_mode_j: dict[str, float]) -> Behaviour:
    """The Behaviour of one run from its named totals ``t`` (``totals`` as the loop keeps them)."""
    has_battery = "soc" in declaration.state
    # a constant-efficiency battery's point has a current slot it leaves at zero
    constant_efficiency = ("internal_resistance_battery" in declaration.parameters
                           and parameters[declaration.P.INTERNAL_RESISTANCE_BATTERY] <= 0.0)
    charge = where(constant_efficiency, False, has_battery and "battery_current_a" in declaration.point)
    lay = declaration.layout
    in_gear = block(totals, lay.gear_at + 1, GEAR_NAMES[:lay.n_gear_slots - 1]) if gears > 0 else {}
    geared = any(positive(time) for time in in_gear.values())
    nan = float("nan")
    return behaviour(
        time_in_mode_s, traction_in_mode_j, braking_in_mode_j,
        {name: in_gear[name] for name in GEAR_NAMES[:gears]} if geared else {},
        where(charge, t["battery_out_ah"], nan), where(charge, t["battery_in_ah"], nan),
        t["battery_terminal_out_j"] if has_battery else nan, t["battery_terminal_in_j"] if has_battery else nan,
        count(t["engine_starts"]))


def road_load(parameters: np.ndarray, coast_down: bool) -> dict[str, float]:
    """The mass and road load a run had, in the form its vehicle file gives them: f_r, C_d,
    A_front and the axle's loss, or a coast-down's A, B, C in SI (``vehicle.coast_down_coefficients``)."""
    chassis = parameters[:len(CHASSIS)]  # every topology's parameters open with the chassis's
    c = dict(zip(CHASSIS, chassis.tolist() if chassis.ndim == 1 else chassis, strict=True))
    if coast_down:
        return {"mass_kg": c["mass_kg"], **vehicle.coast_down_coefficients(
            c["mass_kg"], c["gravity_m_s2"], c["air_density_kg_m3"], c["drag_coefficient"], c["frontal_area_m2"],
            c["rolling_resistance_coefficient"], c["road_load_linear_n_per_mps"])}
    return {name: c[name] for name in ("mass_kg", "rolling_resistance_coefficient", "drag_coefficient",
                                       "frontal_area_m2", "axle_loss_torque_nm", "axle_loss_torque_per_kg_nm")}


def trace_frame(rows: np.ndarray, declaration) -> pd.DataFrame:
    """The per-step trace of a run on the shared loop; modes, limits and the declaration's other
    codes as named categories."""
    frame = pd.DataFrame(rows, columns=list(declaration.columns))
    for column, names in (("mode", declaration.modes), ("limit", declaration.limits), *declaration.codes):
        frame[column] = pd.Categorical.from_codes(frame[column].to_numpy().astype(np.int64), categories=list(names))
    if "gear" in frame:
        frame["gear"] = frame["gear"].astype(np.int8)
    return frame
