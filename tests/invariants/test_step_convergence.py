"""Results do not depend on the step: at the default step (1 s) every shipped vehicle burns (or,
a BEV, draws from its battery) within 0.5 % of what a 0.01 s step gives, on the city, highway,
New York and aggressive cycles, and so do the finer steps 0.2 s and 0.1 s.
benchmarks/convergence.py prints the whole table."""

from __future__ import annotations

import functools

import numpy as np
import pytest

import hevsim
from hevsim.powertrains import power_split
from hevsim.simulate import CONVERGED_STEP_S

TOLERANCE = 0.005  # the floor this repository holds itself to


def figure(summary: hevsim.Summary) -> float:
    """Fuel; where none is burnt (a BEV, a plug-in on its charge), the battery's net energy."""
    return summary.fuel_g if summary.fuel_g > 0.0 else summary.battery_net_energy_j


CYCLES = ("udds", "hwfet", "nycc", "us06")
CASES = [(vehicle, cycle) for vehicle in hevsim.list_vehicles() for cycle in CYCLES]


@functools.cache
def fine_step(vehicle: str, cycle: str) -> hevsim.Summary:
    return hevsim.simulate(vehicle, cycle, 0.01, trace=False).summary


# Where the default step misses the fine step's answer, and why: none since the kick-down is found
# within the step (crank.gear_crossing; insight2000 on US06 had been 406.8 g at 1 s against 410.5 g
# at 0.01 s, -0.90 %).
DEFAULT_STEP_MISSES: dict[tuple[str, str], str] = {}


@pytest.mark.parametrize(("vehicle", "cycle"), [
    pytest.param(*case, marks=pytest.mark.xfail(strict=True, reason=DEFAULT_STEP_MISSES[case]))
    if case in DEFAULT_STEP_MISSES else case for case in CASES])
def test_default_step_gives_the_fine_step_answer(vehicle: str, cycle: str) -> None:
    coarse = hevsim.simulate(vehicle, cycle, trace=False).summary
    fine = fine_step(vehicle, cycle)
    assert coarse.dt_s == CONVERGED_STEP_S == 1.0
    assert figure(coarse) == pytest.approx(figure(fine), rel=TOLERANCE)
    assert coarse.trace_followed == fine.trace_followed


@pytest.mark.parametrize("dt", [0.2, 0.1])
@pytest.mark.parametrize(("vehicle", "cycle"), CASES)
def test_a_finer_step_gives_the_fine_step_answer_too(vehicle: str, cycle: str, dt: float) -> None:
    """A user who refines the step stays within the same bound."""
    coarse = hevsim.simulate(vehicle, cycle, dt, trace=False).summary
    assert figure(coarse) == pytest.approx(figure(fine_step(vehicle, cycle)), rel=TOLERANCE)


def test_a_boundary_a_rounding_error_away_cuts_no_piece() -> None:
    """On SC03 at 0.01 s the Insight's speed once sat 2e-14 m/s below its regeneration speed: a
    piece of 1e-14 s was cut there, the crank's rounding-sized speed mismatch asked 1e5 rad/s²,
    the engine stopped and the car fell 2.1 m/s behind the trace (``loop.MIN_PIECE_S``)."""
    s = hevsim.simulate("insight2000", "sc03", 0.01, trace=False).summary
    assert s.trace_followed and s.speed_error_max_mps < 0.1


def test_the_rest_of_a_step_closes_a_pieces_shortfall_over_the_step() -> None:
    """The thesis set's WVU suburban at 469 s: an engine-off coast falls behind, and the 15 ms left
    of that 1 s step, asked to make the shortfall up at once, had launched at full throttle (2.4 g,
    +0.78 % of the cycle's fuel against a 0.01 s step). Closed over the rest of the step as a
    fine step's driver closes it (``loop.CATCH_UP_S``), the 1 s step gives the fine step's answer."""
    coarse = hevsim.simulate("thesis", "wvu_suburban", trace=False).summary
    assert figure(coarse) == pytest.approx(figure(fine_step("thesis", "wvu_suburban")), rel=TOLERANCE)


def test_a_heavy_launch_does_not_depend_on_the_step() -> None:
    """A 1,500 kg Insight launched at 2 m/s² twenty times (0 to 8 m/s in 4 s, back in 4 s, 1 s
    parked): where the crank cannot keep up once the clutch is in, a whole 1 s step had slipped
    it on at 332 rad/s, 120.7 g against 102.3 g at 0.01 s (+18 %). The car falls behind the trace
    at every step (626 of its 640 m), so the step moves where it catches up: 2 % at most."""
    time_s, speed_mps = [0.0], [0.0]
    for _ in range(20):
        start = time_s[-1]
        time_s += [start + 4.0, start + 8.0, start + 9.0]
        speed_mps += [8.0, 0.0, 0.0]
    cycle = hevsim.DriveCycle("launches", np.array(time_s), np.array(speed_mps))
    heavy = hevsim.variant("insight2000", {"chassis.mass_kg": [1500.0]}, 0)
    coarse, fine = (hevsim.simulate(heavy, cycle, dt, trace=False).summary.fuel_g for dt in (1.0, 0.01))
    assert coarse == pytest.approx(fine, rel=0.02)


def test_the_power_splits_engine_request_is_judged_with_the_soc_as_it_falls() -> None:
    """NYCC's 336th second on prius_jpn: 0.5364 m/s² from 3.219 m/s, the engine stopped and the
    battery draining. Toyota's rules add k·(SOC_target − SOC) to the wheels' power; judged at the
    step's start SOC the request stays 26 W short of engine_off_below_power_w at the step's end,
    so a 1 s step did not cut it, while a 0.01 s step started the engine at 336.96 s. With the SOC
    falling at the piece before's rate the crossing falls inside the step."""
    vehicle = hevsim.load_vehicle("prius_jpn")
    p = vehicle.parameters
    state = power_split.initial_state(p, 3.218688)
    state[power_split.S.SOC] = 0.555541
    v, v_next = 3.218688, 3.755136
    assert np.isnan(power_split.request_share(p, state, v, v_next, 1.0))  # the SOC still
    state[power_split.S.SOC_RATE_PER_S] = -0.000684  # what it lost over that second
    share = power_split.request_share(p, state, v, v_next, 1.0)
    assert 0.9 < share < 1.0
    soc = 0.555541 - 0.000684 * share
    assert power_split.request_excess(p, soc, v, v_next, v_next - v, share) == pytest.approx(0.0, abs=1e-3)


def test_a_gear_held_below_the_schedule_is_left_within_the_step_where_a_higher_one_delivers() -> None:
    """The thesis set on SC03: kicked down to 1st, at 288.00 s a fine step finds 2nd delivering
    at full load again and shifts up. The 1 s step from 288 s, asked its mean speed's torque,
    which 2nd cannot give, had stayed in 1st at 5,300 rpm (3.17 g against the fine run's 1.62 g
    over that second); tested at its start (``crank.gear_crossing``), it shifts up there too."""
    coarse = hevsim.simulate("thesis", "sc03", 1.0).trace.set_index("time_s")
    fine = hevsim.simulate("thesis", "sc03", 0.01).trace
    assert fine["gear"].iloc[28800] == 2 and fine["gear"].iloc[28799] == 1  # 288.00 s, and just before
    assert coarse.loc[287.0, "gear"] == 1 and coarse.loc[288.0, "gear"] == 2
    second = fine.iloc[28800:28900]
    assert coarse.loc[288.0, "fuel_rate_g_s"] == pytest.approx(second["fuel_rate_g_s"].mean(), rel=0.02)
