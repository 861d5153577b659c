"""Per-step invariants of the power split (powertrains/power_split.py), on every shipped vehicle
of that kind, every shipped cycle, at dt = 0.1 s and 1 s: the Willis equation and the lever
balance hold at every step to round-off, and no machine or engine point lies beyond its curve.
Each check is also fed a trace broken on purpose, to see it fire."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import hevsim

from .test_every_step import CYCLES, STEPS_S, at, run

SPLIT_VEHICLES = tuple(n for n in hevsim.list_vehicles() if hevsim.load_vehicle(n).kind == "power_split")
CASES = [pytest.param(v, c, dt, id=f"{v}-{c}-{dt:g}s") for v in SPLIT_VEHICLES for c in CYCLES for dt in STEPS_S]
ROUND_OFF = 1e-9


def gear_set(vehicle: hevsim.Vehicle) -> tuple[float, float]:
    return float(vehicle.spec.planetary.sun_teeth), float(vehicle.spec.planetary.ring_teeth)


def willis_residual(trace: pd.DataFrame, zs: float, zr: float) -> list[str]:
    """ω_s·Zs + ω_r·Zr − ω_c·(Zs + Zr) at every step, against 1e-9 of the largest term."""
    sun, ring, carrier = (trace[c].to_numpy() for c in ("generator_speed_rad_s", "motor_speed_rad_s",
                                                          "engine_speed_rad_s"))
    residual = sun * zs + ring * zr - carrier * (zs + zr)
    scale = 1.0 + np.abs(sun * zs) + np.abs(ring * zr) + np.abs(carrier * (zs + zr))
    bad = np.flatnonzero(np.abs(residual) > ROUND_OFF * scale)
    return [f"Willis residual {residual[k]:.3g} rad/s at {at(trace, k)}" for k in bad[:5]]


def lever_residual(trace: pd.DataFrame, zs: float, zr: float) -> list[str]:
    """MG1's torque on the sun is −Zs/(Zs + Zr) of the engine's."""
    residual = trace.generator_torque_nm.to_numpy() + trace.engine_torque_nm.to_numpy() * zs / (zs + zr)
    bad = np.flatnonzero(np.abs(residual) > ROUND_OFF * (1.0 + trace.engine_torque_nm.abs().to_numpy()))
    return [f"lever residual {residual[k]:.3g} N·m at {at(trace, k)}" for k in bad[:5]]


def beyond_curves(trace: pd.DataFrame, vehicle: hevsim.Vehicle) -> list[str]:
    """No point beyond the engine's full-load curve or speed range, MG1's speed limit or torque
    curve, MG2's speed limit or torque curve."""
    m, p = vehicle.maps, vehicle.spec
    found = []
    engine_w = trace.engine_speed_rad_s.to_numpy()
    running = engine_w > 0.0
    full_load = np.interp(engine_w, m.engine_speed_rad_s[0], m.engine_full_load_nm)
    checks = {
        "engine torque above full load": running & (trace.engine_torque_nm.to_numpy() > full_load * (1 + ROUND_OFF)),
        "engine speed outside idle..governed": running & ((engine_w < p.engine.idle_speed_rad_s * (1 - ROUND_OFF))
                                                          | (engine_w > p.engine.max_speed_rad_s * (1 + ROUND_OFF))),
        "MG1 beyond its speed limit": np.abs(trace.generator_speed_rad_s.to_numpy())
        > p.generator.max_speed_rad_s * (1 + ROUND_OFF),
        "MG1 beyond its torque curve": np.abs(trace.generator_torque_nm.to_numpy())
        > np.interp(np.abs(trace.generator_speed_rad_s.to_numpy()), m.generator_limit_speed_rad_s[0],
                    m.generator_max_torque_nm) * (1 + ROUND_OFF),
        "MG2 beyond its speed limit": trace.motor_speed_rad_s.to_numpy() > p.motor.max_speed_rad_s * (1 + ROUND_OFF),
        "MG2 beyond its torque curve": np.abs(trace.motor_torque_nm.to_numpy())
        > np.interp(trace.motor_speed_rad_s.to_numpy(), m.motor_limit_speed_rad_s[0], m.motor_max_torque_nm)
        * (1 + ROUND_OFF),
    }
    for what, bad in checks.items():
        found += [f"{what} at {at(trace, k)}" for k in np.flatnonzero(bad)[:3]]
    return found


@pytest.mark.parametrize("vehicle, cycle, dt", CASES)
def test_willis_equation_holds_at_every_step(vehicle: str, cycle: str, dt: float) -> None:
    assert willis_residual(run(vehicle, cycle, dt).trace, *gear_set(hevsim.load_vehicle(vehicle))) == []


@pytest.mark.parametrize("vehicle, cycle, dt", CASES)
def test_lever_balance_holds_at_every_step(vehicle: str, cycle: str, dt: float) -> None:
    assert lever_residual(run(vehicle, cycle, dt).trace, *gear_set(hevsim.load_vehicle(vehicle))) == []


@pytest.mark.parametrize("vehicle, cycle, dt", CASES)
def test_no_point_beyond_its_curves(vehicle: str, cycle: str, dt: float) -> None:
    trace = run(vehicle, cycle, dt).trace
    assert (trace.engine_speed_rad_s > 0.0).any()
    assert beyond_curves(trace, hevsim.load_vehicle(vehicle)) == []


@pytest.mark.parametrize("vehicle", SPLIT_VEHICLES)
def test_broken_traces_are_reported(vehicle: str) -> None:
    """MG1's speed, the engine's reaction on the sun and MG2's torque each pushed off at the
    busiest step: each check names that step."""
    v = hevsim.load_vehicle(vehicle)
    zs, zr = gear_set(v)
    intact = run(vehicle, "udds", 1.0).trace
    k = int(np.argmax(intact.engine_torque_nm.to_numpy()))
    broken = intact.copy()
    broken.loc[k, "generator_speed_rad_s"] += 1e-3
    found = willis_residual(broken, zs, zr)
    assert len(found) == 1 and f"step {k} " in found[0]
    broken = intact.copy()
    broken.loc[k, "generator_torque_nm"] *= 1.001
    found = lever_residual(broken, zs, zr)
    assert len(found) == 1 and f"step {k} " in found[0]
    broken = intact.copy()
    broken.loc[k, "motor_torque_nm"] = 1.01 * float(np.max(v.maps.motor_max_torque_nm))
    broken.loc[k, "engine_torque_nm"] = 1.01 * float(np.max(v.maps.engine_full_load_nm))
    found = beyond_curves(broken, v)
    assert any(f.startswith("MG2 beyond") and f"step {k} " in f for f in found)
    assert any(f.startswith("engine torque above") and f"step {k} " in f for f in found)


@pytest.mark.parametrize("vehicle", SPLIT_VEHICLES)
@pytest.mark.parametrize("edge", ["low", "high"])
@pytest.mark.parametrize("cycle", ["us06", "japan_10_15"])
def test_soc_window_holds_from_its_edges(vehicle: str, edge: str, cycle: str) -> None:
    """Started a hair inside either edge of its window (the strategy's, within the pack's), on
    the hardest cycle and the mildest: the SOC never leaves the window (the battery's power is
    limited at its edges within each piece, an engine start's draw included) and the balance
    still closes."""
    from hevsim.plots import soc_window

    from .test_every_step import soc_outside, step_balance_residual

    low, high = soc_window(hevsim.load_vehicle(vehicle).spec)
    soc_initial = low + 5e-4 if edge == "low" else high - 5e-4
    trace = hevsim.simulate(hevsim.variant(vehicle, {"battery.soc_initial": [soc_initial]}, 0), cycle, 0.1).trace
    assert soc_outside(trace, low, high) == []
    assert step_balance_residual(trace) == []
    target = low if edge == "low" else high
    assert abs(trace.soc.to_numpy()[1:] - target).min() < 1e-3  # it did reach the edge it started at


@pytest.mark.parametrize("rotor_kg_m2", [None, 0.1])
@pytest.mark.parametrize("cycle", ["us06", "nycc"])
def test_the_smallest_pack_loses_nothing_and_balances(cycle: str, rotor_kg_m2: float | None) -> None:
    """The smallest pack the schema allows (0.05 A·h), with the shipped and the heaviest rotors:
    where the battery cannot carry what MG1 would spin, the engine's speed change is slowed or
    its start or stop put off, and every step still closes with no loss below zero. The SOC
    keeps to the strategy's window: the starts, stops and speed changes spinning MG1 from the
    battery once took it to 0.31-0.83 on US06 (below 0 with the heaviest rotors), against
    0.45-0.75."""
    from hevsim.plots import soc_window

    from .test_every_step import negative_losses, step_balance_residual

    overrides = {"battery.capacity_ah": [0.05]}
    if rotor_kg_m2:
        overrides |= {"generator.rotor_inertia_kg_m2": [rotor_kg_m2], "motor.rotor_inertia_kg_m2": [rotor_kg_m2]}
    result = hevsim.simulate(hevsim.variant("prius_jpn", overrides, 0), cycle, 0.1)
    assert negative_losses(result.trace) == []
    assert step_balance_residual(result.trace) == []
    low, high = soc_window(hevsim.load_vehicle("prius_jpn").spec)
    assert low - 1e-9 <= result.summary.soc_min and result.summary.soc_max <= high + 1e-9


def test_the_rules_start_the_engine_for_a_climb_mg2_cannot_make_alone() -> None:
    """0 → 12 m/s up a 30 % grade: the power the rules ask for at rest is next to none, so the
    engine was never started, and the car stood the whole cycle with MG2 at its torque limit.
    Now it climbs 1,264 m of 4,980 (ECMS on the same car: 1,269 m)."""
    time = np.arange(441.0)
    speed = np.interp(time, [0, 5, 20, 420, 435, 440], [0, 0, 12, 12, 0, 0])
    s = hevsim.simulate("prius_jpn", hevsim.DriveCycle("climb", time, speed, np.full(time.size, 0.30)),
                        trace=False).summary
    assert s.distance_m > 1000.0 and s.fuel_g > 0.0, (s.distance_m, s.fuel_g)
