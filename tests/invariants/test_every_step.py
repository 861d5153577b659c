"""Physical invariants, step by step, of every vehicle on the shared loop, on every shipped cycle,
at dt = 0.1 s and 1 s.

Each invariant is a function of a run's trace (and, where it needs one, a figure of its summary)
that returns what it found wrong, one line per violation, naming the step; the tests at the end
feed those functions traces broken on purpose, so that every check is seen to fire.

Trace conventions (hevsim.powertrains.declaration): a column ending in ``_w`` is a power, the
step's mean; ``_loss_w`` a dissipation; ``fuel_w`` (the fuel at its LHV) and
``battery_chemical_w`` (the cells) are where the energy comes from; every other power but the
internal flows below is where it goes (a loss, a load, or a change of stored energy).
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pandas as pd
import pytest

import hevsim
from hevsim.powertrains import TOPOLOGIES
from hevsim.powertrains.declaration import NOT_IN_BALANCE
from hevsim.powertrains.loop import gap_left

LOOP_VEHICLES = tuple(n for n in hevsim.list_vehicles() if hevsim.load_vehicle(n).kind in TOPOLOGIES)
CYCLES = tuple(hevsim.list_cycles())
STEPS_S = (0.1, 1.0)
CASES = [pytest.param(v, c, dt, id=f"{v}-{c}-{dt:g}s") for v in LOOP_VEHICLES for c in CYCLES for dt in STEPS_S]


def has_engine(name: str) -> bool:
    return hasattr(hevsim.load_vehicle(name).spec, "engine")


def has_battery(name: str) -> bool:
    return hasattr(hevsim.load_vehicle(name).spec, "battery")


def has_soc_floor(name: str) -> bool:
    """A hybrid whose strategy has a SOC floor (``control.soc_low``), below which its engine charges."""
    return hasattr(getattr(hevsim.load_vehicle(name).spec, "control", None), "soc_low")


# From the SOC floor the engine charges, while the car brakes too: each hybrid on every cycle at 1 s.
FLOOR_CASES = [pytest.param(v, c, 1.0, id=f"{v}-{c}-from-soc-low") for v in LOOP_VEHICLES if has_soc_floor(v)
               for c in CYCLES]


def has_soc_window(name: str) -> bool:
    """A traction battery with hard SOC limits in its file (battery.soc_min, battery.soc_max)."""
    return getattr(getattr(hevsim.load_vehicle(name).spec, "battery", None), "soc_min", None) is not None


def cases_of(select) -> list:
    return [case for case in CASES if select(case.values[0])]


# Where the energy comes from, and the powers between two components whose two sides are both
# already in the balance (the cells' terminals, and their power split by sign; a machine's
# electrical side; the accessories' share of the terminal power). A topology that adds such a
# flow must name it here, after checking that both its ends are accounted for.
SOURCES = ("fuel_w", "battery_chemical_w")
INTERNAL_FLOWS = ("battery_terminal_w", "battery_terminal_out_w", "battery_terminal_in_w", "battery_in_braking_w",
                  "machine_electrical_w", "motor_electrical_w", "cranking_w", "generator_electrical_w",
                  "regen_to_battery_w", "battery_accessory_w")
ROUND_OFF = 1e-9          # relative: what double-precision sums over a cycle leave
SHORTFALL = 1e-6         # relative, of a torque or a speed: the loop's bisection stops at 1e-11 m/s


@functools.cache
def run(vehicle: str, cycle: str, dt: float) -> hevsim.Result:
    """One traced run, shared by every test (none may change its trace: the broken-trace tests copy it)."""
    return hevsim.simulate(vehicle, cycle, dt, trace=True)


@functools.cache
def started_at_soc_low(vehicle: str, cycle: str, dt: float) -> hevsim.Result:
    """A run started at the SOC where the strategy must start the engine (``control.soc_low``)."""
    return hevsim.simulate(vehicle, cycle, dt, soc_initial=hevsim.load_vehicle(vehicle).spec.control.soc_low)


def at(trace: pd.DataFrame, k: int) -> str:
    return f"step {k} (t = {trace.time_s.iloc[k]:.6g} s)"


# --- the checks ---------------------------------------------------------------------------------

def loss_columns(trace: pd.DataFrame) -> list[str]:
    return [c for c in trace.columns if c.endswith("_loss_w")]


def negative_losses(trace: pd.DataFrame) -> list[str]:
    """Every ``*_loss_w`` ≥ −1e-9·(1 + fuel_w + |battery_chemical_w|) at every step."""
    scale = 1.0 + trace.fuel_w.to_numpy() + np.abs(trace.battery_chemical_w.to_numpy())
    found = []
    for column in loss_columns(trace):
        values = trace[column].to_numpy()
        bad = np.flatnonzero(values < -ROUND_OFF * scale)
        found += [f"{column} = {values[k]:.6g} W at {at(trace, k)}" for k in bad[:5]]
    return found


def brake_efficiency(trace: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """(steps with fuel burnt, the engine's shaft output over its fuel power at each): the
    shaft output is what the fuel gives less the engine's loss, rev-match blips included."""
    fuel = trace.fuel_w.to_numpy()
    fired = np.flatnonzero(fuel > 0.0)
    return fired, (fuel[fired] - trace.engine_loss_w.to_numpy()[fired]) / fuel[fired]


def efficiency_above_peak(trace: pd.DataFrame, peak: float) -> list[str]:
    fired, efficiency = brake_efficiency(trace)
    bad = np.flatnonzero(efficiency > peak * (1.0 + ROUND_OFF))
    return [f"brake efficiency {efficiency[i]:.6f} > peak {peak:.6f} at {at(trace, fired[i])}" for i in bad[:5]]


def balance_columns(trace: pd.DataFrame) -> list[str]:
    """Where the energy goes: every power but the sources and the internal flows."""
    return [c for c in trace.columns if c.endswith("_w") and c not in SOURCES + INTERNAL_FLOWS]


def trace_balance(trace: pd.DataFrame, dt: float) -> tuple[float, float, float]:
    """(sources J, sinks J, throughput J) integrated from the trace's own columns; the
    throughput Σ|each term's total| is the scale the residual is judged on."""
    sources = {c: dt * float(np.sum(trace[c].to_numpy())) for c in SOURCES}
    sinks = {c: dt * float(np.sum(trace[c].to_numpy())) for c in balance_columns(trace)}
    throughput = sum(abs(v) for v in sources.values()) + sum(abs(v) for v in sinks.values())
    return sum(sources.values()), sum(sinks.values()), throughput


def trace_balance_residual(trace: pd.DataFrame, dt: float) -> list[str]:
    sources, sinks, throughput = trace_balance(trace, dt)
    if abs(sources - sinks) > ROUND_OFF * throughput:
        return [f"sources {sources:.9g} J − sinks {sinks:.9g} J = {sources - sinks:.3g} J "
                f"> 1e-9 × throughput {throughput:.6g} J"]
    return []


def step_balance_residual(trace: pd.DataFrame) -> list[str]:
    """Each step closes on its own: its sources' powers equal its sinks' to round-off."""
    sources = trace[list(SOURCES)].to_numpy().sum(axis=1)
    sinks = trace[balance_columns(trace)].to_numpy()
    scale = 1.0 + np.abs(trace[list(SOURCES)].to_numpy()).sum(axis=1) + np.abs(sinks).sum(axis=1)
    residual = sources - sinks.sum(axis=1)
    bad = np.flatnonzero(np.abs(residual) > ROUND_OFF * scale)
    return [f"residual {residual[k]:.3g} W of {scale[k]:.6g} W at {at(trace, k)}" for k in bad[:5]]


def end_speed(trace: pd.DataFrame, dt: float) -> float:
    """The speed at the end of the last step: row k holds the speed at the start of step k."""
    return float(trace.speed_mps.iloc[-1] + trace.acceleration_mps2.iloc[-1] * dt)


def distance_mismatch(trace: pd.DataFrame, dt: float, distance_m: float) -> list[str]:
    """Each step's distance (the trace's ``distance_m`` holds each step's start; the summary its
    end) is the trapezoid of its boundary speeds, dt·(v_k + v_{k+1})/2, to round-off: the speed is
    linear within a step the car drives as asked. Where a named limit binds, a piece of the step
    fell behind and the speed has kinks inside it (a piece coasting, the next accelerating): its
    distance then lies between 0 and dt·max(v) over the step's two speeds and the trace's next one."""
    v = np.append(trace.speed_mps.to_numpy(), end_speed(trace, dt))
    covered = np.diff(np.append(trace.distance_m.to_numpy(), distance_m))
    trapezoid = dt * 0.5 * (v[1:] + v[:-1])
    limited = trace.limit.astype(str).to_numpy() != "none"
    desired_next = np.append(trace.speed_desired_mps.to_numpy()[1:], v[-1])
    low = -ROUND_OFF * (1.0 + trapezoid)
    high = dt * np.maximum(np.maximum(v[1:], v[:-1]), desired_next) + ROUND_OFF * (1.0 + trapezoid)
    off = np.where(limited, np.where(covered < low, covered - low, np.maximum(covered - high, 0.0)),
                   covered - trapezoid)
    steps = np.flatnonzero(np.abs(off) > ROUND_OFF * (1.0 + covered))
    return [f"{at(trace, k)}: covers {covered[k]:.9g} m, off by {off[k]:.3g} m (limit {trace.limit.iloc[k]})"
            for k in steps[:3]]


def soc_outside(trace: pd.DataFrame, soc_min: float, soc_max: float) -> list[str]:
    soc = trace.soc.to_numpy()
    bad = np.flatnonzero((soc < soc_min - ROUND_OFF) | (soc > soc_max + ROUND_OFF))
    return [f"soc {soc[k]:.12g} outside [{soc_min}, {soc_max}] at {at(trace, k)}" for k in bad[:5]]


def regeneration_beyond_braking(summary: hevsim.Summary) -> list[str]:
    """No more energy into the battery from braking than the wheels gave up braking."""
    if summary.energy_regen_braking_j > summary.wheel_energy_braking_j:
        return [f"regenerated {summary.energy_regen_braking_j:.6g} J > braking at the wheels "
                f"{summary.wheel_energy_braking_j:.6g} J"]
    return []


def battery_output_split_wrong(summary: hevsim.Summary) -> list[str]:
    """The battery's output is split into the machines' (``energy_assist_j``) and the
    accessories' share (``energy_accessory_j``): neither below zero, the accessories' share no
    more than all the accessories drew (a generator carries them while the battery charges)."""
    found, scale = [], ROUND_OFF * (1.0 + summary.energy_consumed_j)
    if summary.energy_assist_j < -scale:
        found.append(f"the machines drew {summary.energy_assist_j:.6g} J from the battery")
    if not -scale <= summary.energy_accessory_j <= summary.energy_balance_j["accessory_j"] + scale:
        found.append(f"the battery carried {summary.energy_accessory_j:.6g} J of accessories that drew "
                     f"{summary.energy_balance_j['accessory_j']:.6g} J")
    return found


def shortfall_without_limit(trace: pd.DataFrame) -> list[str]:
    """The wheels get the torque asked, or a named limit binds: the car falls behind for a reason."""
    asked, got = trace.wheel_torque_asked_nm.to_numpy(), trace.wheel_torque_nm.to_numpy()
    short = got < asked - SHORTFALL * (1.0 + np.abs(asked))
    bad = np.flatnonzero(short & (trace.limit.astype(str).to_numpy() == "none"))
    return [f"wheel torque {got[k]:.9g} N·m < asked {asked[k]:.9g} N·m with no limit at {at(trace, k)}"
            for k in bad[:5]]


def behind_without_limit(trace: pd.DataFrame, dt: float) -> list[str]:
    """A step ends below the speed the driver aimed at only if a named limit binds in it. The
    aim is the trace's next speed, less what is left of the gap the car started the step with
    (``loop.gap_left``); the last step, whose next trace speed is not in the trace, is left out."""
    desired, speed = trace.speed_desired_mps.to_numpy(), trace.speed_mps.to_numpy()
    aim = np.maximum(desired[1:] - (desired[:-1] - speed[:-1]) * gap_left(dt), 0.0)
    behind = speed[1:] < aim - SHORTFALL * (1.0 + aim)
    bad = np.flatnonzero(behind & (trace.limit.astype(str).to_numpy()[:-1] == "none"))
    return [f"ends at {speed[k + 1]:.9g} m/s, aimed at {aim[k]:.9g} m/s, with no limit at {at(trace, k)} "
            f"(mode {trace['mode'].iloc[k]})" for k in bad[:5]]


def negative_speed_or_brake_force(trace: pd.DataFrame) -> list[str]:
    found = []
    for column in ("speed_mps", "friction_brake_force_n"):
        values = trace[column].to_numpy()
        found += [f"{column} = {values[k]:.6g} at {at(trace, k)}" for k in np.flatnonzero(values < 0.0)[:5]]
    return found


# --- every vehicle, every cycle, both steps ------------------------------------------------------

@pytest.mark.parametrize("kind", sorted({hevsim.load_vehicle(v).kind for v in LOOP_VEHICLES}))
def test_every_internal_flow_is_known_here(kind: str) -> None:
    """The trace's balance leaves out INTERNAL_FLOWS only: a flow a topology declares internal
    must be named there too, once both its ends are seen to be in the balance."""
    declaration = TOPOLOGIES[kind].DECLARATION
    assert set(declaration.internal_flows) | set(NOT_IN_BALANCE) <= set(INTERNAL_FLOWS)


@pytest.mark.parametrize("vehicle, cycle, dt", CASES)
def test_no_loss_is_negative(vehicle: str, cycle: str, dt: float) -> None:
    """Dissipation is never negative, at any step: no component creates energy."""
    trace = run(vehicle, cycle, dt).trace
    assert loss_columns(trace)
    assert negative_losses(trace) == []


@pytest.mark.parametrize("vehicle, cycle, dt", cases_of(has_engine))
def test_engine_never_beats_its_map(vehicle: str, cycle: str, dt: float) -> None:
    """At no step is the engine's brake efficiency above the best of its own tables."""
    trace = run(vehicle, cycle, dt).trace
    if brake_efficiency(trace)[0].size == 0 and hasattr(hevsim.load_vehicle(vehicle).spec.control, "soc_low"):
        trace = started_at_soc_low(vehicle, cycle, dt).trace  # a series hybrid whose SOC stayed above its floor
    assert brake_efficiency(trace)[0].size > 0  # the engine ran
    assert efficiency_above_peak(trace, hevsim.load_vehicle(vehicle).peak_brake_efficiency) == []


@pytest.mark.parametrize("vehicle, cycle, dt", CASES)
def test_summary_energy_balance_closes(vehicle: str, cycle: str, dt: float) -> None:
    s = run(vehicle, cycle, dt).summary
    assert s.energy_throughput_j > 0.0
    assert abs(s.energy_balance_residual_j) <= ROUND_OFF * s.energy_throughput_j


@pytest.mark.parametrize("vehicle, cycle, dt", CASES)
def test_energy_balance_closes_from_the_trace(vehicle: str, cycle: str, dt: float) -> None:
    """Σ dt·(fuel_w + battery_chemical_w) = Σ dt·(every other power), from the trace's columns
    alone, to 1e-9 of the throughput; and the trace's throughput is the summary's."""
    result = run(vehicle, cycle, dt)
    assert trace_balance_residual(result.trace, dt) == []
    assert trace_balance(result.trace, dt)[2] == pytest.approx(result.summary.energy_throughput_j, rel=1e-9)


@pytest.mark.parametrize("vehicle, cycle, dt", CASES)
def test_every_step_energy_balance_closes(vehicle: str, cycle: str, dt: float) -> None:
    assert step_balance_residual(run(vehicle, cycle, dt).trace) == []


@pytest.mark.parametrize("vehicle, cycle, dt", CASES)
def test_distance_is_the_integral_of_speed(vehicle: str, cycle: str, dt: float) -> None:
    """Each step covers dt·(v_k + v_{k+1})/2 of the trace's speeds to 1e-9 (``distance_mismatch``),
    and the summary's distance is where the last one ends."""
    result = run(vehicle, cycle, dt)
    assert result.summary.distance_m > 0.0
    assert distance_mismatch(result.trace, dt, result.summary.distance_m) == []


@pytest.mark.parametrize("vehicle, cycle, dt", cases_of(has_soc_window))
def test_soc_stays_in_the_battery_window(vehicle: str, cycle: str, dt: float) -> None:
    battery = hevsim.load_vehicle(vehicle).spec.battery
    assert soc_outside(run(vehicle, cycle, dt).trace, battery.soc_min, battery.soc_max) == []


@pytest.mark.parametrize("vehicle, cycle, dt", cases_of(has_battery))
def test_regeneration_never_exceeds_braking_energy(vehicle: str, cycle: str, dt: float) -> None:
    assert regeneration_beyond_braking(run(vehicle, cycle, dt).summary) == []


@pytest.mark.parametrize("vehicle, cycle, dt", cases_of(has_battery))
def test_battery_output_splits_into_machines_and_accessories(vehicle: str, cycle: str, dt: float) -> None:
    assert battery_output_split_wrong(run(vehicle, cycle, dt).summary) == []


@pytest.mark.parametrize("vehicle, cycle, dt", FLOOR_CASES)
def test_the_batterys_energies_hold_from_the_floor(vehicle: str, cycle: str, dt: float) -> None:
    """From its floor the engine charges, while the car brakes too. That charge is no regeneration
    (the power split had counted 36.9 kJ more than its wheels gave up braking on UDDS), and what a
    generating machine gives the accessories is none of the battery's output (the Insight from
    SOC 0.05 had had its machines draw −21.9 kJ)."""
    summary = started_at_soc_low(vehicle, cycle, dt).summary
    assert regeneration_beyond_braking(summary) + battery_output_split_wrong(summary) == []


@pytest.mark.parametrize("vehicle, cycle, dt", CASES)
def test_car_falls_behind_only_at_a_named_limit(vehicle: str, cycle: str, dt: float) -> None:
    assert shortfall_without_limit(run(vehicle, cycle, dt).trace) == []


@pytest.mark.parametrize("vehicle, cycle, dt", CASES)
def test_car_ends_a_step_behind_only_at_a_named_limit(vehicle: str, cycle: str, dt: float) -> None:
    """The same from the speeds: a step that ends slower than the driver asked names its limit."""
    assert behind_without_limit(run(vehicle, cycle, dt).trace, dt) == []


@pytest.mark.parametrize("vehicle, cycle, dt", CASES)
def test_speed_and_friction_brake_force_never_negative(vehicle: str, cycle: str, dt: float) -> None:
    assert negative_speed_or_brake_force(run(vehicle, cycle, dt).trace) == []


# --- each check fires on a trace broken on purpose ---------------------------------------------

SAMPLE_CYCLE, SAMPLE_DT = "udds", 1.0


def sample(vehicle: str) -> tuple[pd.DataFrame, hevsim.Summary]:
    """A copy of a real trace (UDDS, 1 s), free to break, and its run's summary."""
    result = run(vehicle, SAMPLE_CYCLE, SAMPLE_DT)
    return result.trace.copy(), result.summary


def busiest(values) -> int:
    """The step where ``values`` is largest: a break there is one of a real operating point."""
    return int(np.argmax(np.asarray(values)))


@pytest.mark.parametrize("vehicle", LOOP_VEHICLES)
def test_negative_loss_is_reported(vehicle: str) -> None:
    """Each loss column in turn, one step made negative beyond round-off: reported, by name."""
    intact, _ = sample(vehicle)
    k = len(intact) // 2
    scale = 1.0 + intact.fuel_w.iloc[k] + abs(intact.battery_chemical_w.iloc[k])
    for column in loss_columns(intact):
        broken = intact.copy()
        broken.loc[k, column] = -1e-6 * scale
        found = negative_losses(broken)
        assert len(found) == 1 and found[0].startswith(f"{column} = ") and f"step {k} " in found[0], column


@pytest.mark.parametrize("vehicle", [v for v in LOOP_VEHICLES if has_engine(v)])
def test_engine_beating_its_map_is_reported(vehicle: str) -> None:
    """The fuel of the best step halved, its shaft output kept: twice the efficiency, reported."""
    broken, _ = sample(vehicle)
    if brake_efficiency(broken)[0].size == 0:
        broken = started_at_soc_low(vehicle, SAMPLE_CYCLE, SAMPLE_DT).trace.copy()
    fired, efficiency = brake_efficiency(broken)
    k = int(fired[busiest(efficiency)])
    shaft_w = broken.fuel_w.iloc[k] - broken.engine_loss_w.iloc[k]
    broken.loc[k, "fuel_w"] = 0.5 * broken.fuel_w.iloc[k]
    broken.loc[k, "engine_loss_w"] = broken.fuel_w.iloc[k] - shaft_w
    peak = hevsim.load_vehicle(vehicle).peak_brake_efficiency
    found = efficiency_above_peak(broken, peak)
    assert len(found) == 1 and f"step {k} " in found[0]


@pytest.mark.parametrize("vehicle", LOOP_VEHICLES)
def test_broken_balance_is_reported(vehicle: str) -> None:
    """One step's source power halved: the trace's balance and that step's no longer close."""
    broken, _ = sample(vehicle)
    source = "fuel_w" if broken.fuel_w.abs().sum() > 0.0 else "battery_chemical_w"
    k = busiest(broken[source].abs())
    broken.loc[k, source] = 0.5 * broken[source].iloc[k]
    assert len(trace_balance_residual(broken, SAMPLE_DT)) == 1
    found = step_balance_residual(broken)
    assert len(found) == 1 and f"step {k} " in found[0]


@pytest.mark.parametrize("vehicle", LOOP_VEHICLES)
def test_wrong_distance_is_reported(vehicle: str) -> None:
    """A speed raised by 1 m/s at one step: 1 m more by the trapezoid than the run travelled."""
    broken, summary = sample(vehicle)
    k = busiest(broken.speed_mps)
    broken.loc[k, "speed_mps"] += 1.0
    found = distance_mismatch(broken, SAMPLE_DT, summary.distance_m)
    assert len(found) == 2 and f"step {k - 1} " in found[0] and f"step {k} " in found[1]


@pytest.mark.parametrize("vehicle", [v for v in LOOP_VEHICLES if has_soc_window(v)])
def test_soc_outside_window_is_reported(vehicle: str) -> None:
    broken, _ = sample(vehicle)
    battery = hevsim.load_vehicle(vehicle).spec.battery
    broken.loc[3, "soc"] = battery.soc_max + 1e-6
    broken.loc[7, "soc"] = battery.soc_min - 1e-6
    found = soc_outside(broken, battery.soc_min, battery.soc_max)
    assert len(found) == 2 and "step 3 " in found[0] and "step 7 " in found[1]


@pytest.mark.parametrize("vehicle", [v for v in LOOP_VEHICLES if has_battery(v)])
def test_regeneration_beyond_braking_is_reported(vehicle: str) -> None:
    _, summary = sample(vehicle)
    assert summary.wheel_energy_braking_j > 0.0
    broken = dataclasses.replace(summary, energy_regen_braking_j=1.001 * summary.wheel_energy_braking_j)
    assert len(regeneration_beyond_braking(broken)) == 1


@pytest.mark.parametrize("vehicle", [v for v in LOOP_VEHICLES if has_battery(v)])
def test_wrong_battery_output_split_is_reported(vehicle: str) -> None:
    _, summary = sample(vehicle)
    drawn, margin = summary.energy_balance_j["accessory_j"], 1e-6 * summary.energy_consumed_j
    assert margin > 0.0
    assert len(battery_output_split_wrong(dataclasses.replace(summary, energy_assist_j=-margin))) == 1
    assert len(battery_output_split_wrong(dataclasses.replace(summary, energy_accessory_j=drawn + margin))) == 1


@pytest.mark.parametrize("vehicle", LOOP_VEHICLES)
def test_shortfall_without_limit_is_reported(vehicle: str) -> None:
    """The wheels given 10 % less than asked at a step with no limit: reported; the same step
    with a named limit is not."""
    broken, _ = sample(vehicle)
    free = broken.limit.astype(str).to_numpy() == "none"
    k = busiest(np.where(free, broken.wheel_torque_asked_nm.to_numpy(), -np.inf))
    broken.loc[k, "wheel_torque_nm"] = 0.9 * broken.wheel_torque_asked_nm.iloc[k]
    found = shortfall_without_limit(broken)
    assert len(found) == 1 and f"step {k} " in found[0]
    named = [name for name in broken.limit.cat.categories if name != "none"][0]
    broken.loc[k, "limit"] = named
    assert shortfall_without_limit(broken) == []


@pytest.mark.parametrize("vehicle", LOOP_VEHICLES)
def test_step_ending_behind_without_limit_is_reported(vehicle: str) -> None:
    """The speed a step ends at lowered by 0.1 m/s where no limit binds: reported; with a named
    limit at that step, not."""
    broken, _ = sample(vehicle)
    free = broken.limit.astype(str).to_numpy()[:-1] == "none"
    k = busiest(np.where(free, broken.speed_desired_mps.to_numpy()[1:], -np.inf))
    assert behind_without_limit(broken, SAMPLE_DT) == []
    broken.loc[k + 1, "speed_mps"] -= 0.1
    found = behind_without_limit(broken, SAMPLE_DT)
    assert len(found) == 1 and f"step {k} " in found[0]
    broken.loc[k, "limit"] = [name for name in broken.limit.cat.categories if name != "none"][0]
    assert behind_without_limit(broken, SAMPLE_DT) == []


@pytest.mark.parametrize("vehicle", LOOP_VEHICLES)
def test_negative_speed_or_brake_force_is_reported(vehicle: str) -> None:
    broken, _ = sample(vehicle)
    broken.loc[5, "speed_mps"] = -1e-12
    broken.loc[9, "friction_brake_force_n"] = -1e-12
    found = negative_speed_or_brake_force(broken)
    assert len(found) == 2 and found[0].startswith("speed_mps") and "step 5 " in found[0]
    assert found[1].startswith("friction_brake_force_n") and "step 9 " in found[1]
