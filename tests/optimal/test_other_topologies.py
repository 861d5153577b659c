"""DP and ECMS on the shipped series hybrid, the power split and the thesis's IMA set: the optimum
beats every rule, the DP's optimum survives its replay through the forward model, ECMS comes
near it, and every run stays in its window.

At a 1 s step (the DP's stage; the comparison is made at one step for all strategies)."""

import math
from functools import cache

import numpy as np
import pytest

import hevsim
from hevsim.errors import InputError
from hevsim.optimal import standstill_break_even
from hevsim.optimality import compare

DT = 1.0
CYCLES = ("nycc", "udds", "hwfet")
# How far the DP's optimum moves when its grids are refined: the margin by which a rule may seem to beat it.
GRID_ERROR = 0.005
# The DP's SOC window: each vehicle file's control.soc_low and soc_high.
WINDOW = {"advisor_small_series": (0.4, 0.8), "prius_jpn": (0.45, 0.75), "thesis": (0.2, 0.8)}


def cases(misses: dict) -> list:
    """Each (vehicle, cycle), a strict xfail where ``misses`` gives the measured reason."""
    return [pytest.param(vehicle, cycle, marks=pytest.mark.xfail(strict=True, reason=misses[vehicle, cycle]))
            if (vehicle, cycle) in misses else pytest.param(vehicle, cycle)
            for vehicle in WINDOW for cycle in CYCLES]


@cache
def table(vehicle: str, cycle: str):
    return compare(vehicle, cycle, DT)


@pytest.mark.parametrize(("vehicle", "cycle"), cases({}))
def test_the_optimum_is_at_most_every_strategy(vehicle, cycle):
    t = table(vehicle, cycle)
    optimum = t.loc["dp", "fuel_l_per_100km"]
    for strategy, row in t.iterrows():
        assert row.trace_followed, strategy
        assert optimum <= row.fuel_l_per_100km * (1.0 + GRID_ERROR), strategy


# The power split's DP tracks the engine's speed (``power_split.engine_states``): knowing only whether the
# engine ran, it had priced none of its rotating energy nor its rate limit, and its replay had burnt 6.0 %
# more than it planned on NYCC, 1.7 % on UDDS.
@pytest.mark.parametrize(("vehicle", "cycle"), cases({}))
def test_the_replayed_optimum_is_the_dps_and_keeps_its_window(vehicle, cycle):
    s = hevsim.simulate(vehicle, cycle, DT, strategy="dp", trace=False).summary
    low, high = WINDOW[vehicle]
    assert abs(s.soc_end - s.soc_start) <= 0.005  # charge-sustaining, as the DP's final constraint asks
    assert low <= s.soc_min and s.soc_max <= high
    assert abs(s.energy_balance_residual_j) <= 1e-9 * s.energy_throughput_j
    assert s.fuel_g == pytest.approx(s.optimum["dp_fuel_g"], rel=0.01)


# Adaptive ECMS's factor is held at or below the car's standstill break-even (the power split's
# 3.78), its integral frozen while it is held there: unheld, the feedback lifted s past it on the
# power split's NYCC, and adaptive ECMS was 5.8 % above the DP (4.4 % held).
# The power split's DP tracks the engine's speed and prices the round trips of its rotating energy through
# MG1; ECMS counts that energy as kept in the battery (``stored_w``). On NYCC the replayed optimum fell from
# 90.77 g to 86.93 g, and ECMS, unchanged, is that much further above it.
ECMS_UNTRACKED_SPEED = {("prius_jpn", "nycc"): "ECMS counts the engine's rotating energy as stored: adaptive ECMS "
                                               "is 9.3 % above the DP that tracks the engine's speed on the power "
                                               "split's NYCC (4.4 % above the DP that did not, before the axle's drag)"}
TUNED_UNTRACKED_SPEED = {("prius_jpn", "nycc"): "no constant factor balances the power split's NYCC (at s = 3.137 it "
                                                "ends 0.052 above its start), and ECMS counts the engine's rotating "
                                                "energy as stored: SOC-corrected, tuned ECMS is 14.2 % above the DP "
                                                "(2.9 % above the DP that did not track the engine's speed, before "
                                                "the axle's drag)"}


@pytest.mark.parametrize(("vehicle", "cycle"), cases(ECMS_UNTRACKED_SPEED))
def test_adaptive_ecms_within_5_percent_of_the_optimum(vehicle, cycle):
    assert table(vehicle, cycle).loc["ecms", "gap_to_dp_percent"] <= 5.0


@pytest.mark.parametrize("vehicle", [*WINDOW, "insight2000"])
def test_charging_parked_costs_more_than_the_engines_best(vehicle):
    """A joule stored parked has passed through the engine at best at its peak efficiency, then
    through a machine and the battery: its break-even factor lies above 1/η_peak. Every shipped
    hybrid can charge parked (the IMA with its engine idling, declutched), so it is finite."""
    loaded = hevsim.load_vehicle(vehicle)
    ceiling = standstill_break_even(loaded, loaded.parameters, DT)
    assert 1.0 / loaded.peak_brake_efficiency < ceiling < math.inf
    assert hevsim.simulate(vehicle, "nycc", DT, strategy="ecms", trace=False).summary.optimum[
        "equivalence_ceiling"] == ceiling


@pytest.mark.parametrize(("vehicle", "cycle"), cases(TUNED_UNTRACKED_SPEED))
def test_tuned_ecms_within_3_percent_of_the_optimum(vehicle, cycle):
    assert table(vehicle, cycle).loc["ecms_tuned", "gap_to_dp_percent"] <= 3.0


# What no feedback on SOC can sustain, measured: NYCC's ten minutes are too short for the series
# hybrid's integral term to work off the distance from s₀ (1/η_peak = 2.93) to the cycle's
# balancing factor (3.51). The target's fall with the car's kinetic energy takes the share of it
# that braking has stored so far; the thesis set's last deceleration stores more than that.
SHORT_CYCLE = ("adaptive ECMS ends the series hybrid's NYCC 0.0129 below its start: s₀ = 2.93 and the cycle's "
               "balancing factor 3.50 are too far apart for its 10 minutes")
# The power split's NYCC has no constant factor that balances it: the final SOC jumps across the
# start at s = 3.137, from short of it to 0.052 above it.
NO_BALANCING_FACTOR = "no constant factor balances the power split's NYCC: at s = 3.137 its SOC ends 0.052 above"
UNBALANCED = {("advisor_small_series", "ecms", "nycc"): SHORT_CYCLE,
              ("prius_jpn", "ecms_tuned", "nycc"): NO_BALANCING_FACTOR,
              ("thesis", "ecms", "hwfet"): "adaptive ECMS ends the thesis set's HWFET 0.012 above its start: its last "
                                           "deceleration, from 26 m/s, stores 0.048 of SOC, a larger share of the "
                                           "car's kinetic energy than its braking had stored before"}


@pytest.mark.parametrize("vehicle", WINDOW)
@pytest.mark.parametrize("strategy", ["ecms", "ecms_tuned"])
@pytest.mark.parametrize("cycle", CYCLES)
def test_ecms_is_charge_sustaining_and_keeps_its_window(vehicle, strategy, cycle, request):
    if (vehicle, strategy, cycle) in UNBALANCED:
        request.applymarker(pytest.mark.xfail(strict=True, reason=UNBALANCED[vehicle, strategy, cycle]))
    s = hevsim.simulate(vehicle, cycle, DT, strategy=strategy, trace=False).summary
    low, high = WINDOW[vehicle]
    assert low <= s.soc_min and s.soc_max <= high
    assert abs(s.soc_end - s.soc_start) <= 0.01


# US06, on which ECMS's gains and ceiling were not chosen: adaptive ECMS ends each of these short.
US06_SHORT = {
    "advisor_small_series": "adaptive ECMS ends the series hybrid's US06 0.062 below its start: s is held at the "
                            "standstill break-even (3.69), which this cycle's charge needs s to pass (0.003 below "
                            "without the ceiling, before the axle's drag)",
    "prius_jpn": "adaptive ECMS ends the power split's US06 0.030 below its start, the car behind the trace for "
                 "its power (the same without the ceiling, before the axle's drag)",
    "thesis": "adaptive ECMS ends the thesis set's US06 0.030 below its start, the car behind the trace in places",
}


@pytest.mark.parametrize("vehicle", [pytest.param(v, marks=pytest.mark.xfail(strict=True, reason=why))
                                     for v, why in US06_SHORT.items()])
def test_adaptive_ecms_is_charge_sustaining_on_us06(vehicle):
    s = hevsim.simulate(vehicle, "us06", DT, strategy="ecms", trace=False).summary
    assert abs(s.soc_end - s.soc_start) <= 0.01


def long_descent() -> hevsim.DriveCycle:
    """400 s down an 8 % hill: 1.5 m/s² to 15 m/s, held, and 1.5 m/s² back to rest. The brakes
    give more than the battery can take: it fills to the top of its window."""
    time = np.arange(401.0)
    speed = np.minimum(np.minimum(0.15 * time, 15.0), np.maximum(0.15 * (400.0 - time), 0.0))
    return hevsim.DriveCycle("descent", time, speed, np.full(time.size, -0.08))


@pytest.mark.parametrize("vehicle", [*WINDOW, "insight2000"])
def test_down_a_long_hill_the_optimum_burns_no_more_than_the_rules(vehicle):
    """The power split's DP had burnt 18 g down this hill, its replay 49 g, where Toyota's rules
    burnt none: a step past the window's top was priced as a penalty, so the DP spun the engine
    to store less; and at the top the power split found braking with the engine stopped
    infeasible, so the replay started it. Measured now: the replay 0 g, the rules 0 to 0.14 g."""
    cycle = long_descent()
    own = hevsim.simulate(vehicle, cycle, DT, trace=False).summary
    optimum = hevsim.simulate(vehicle, cycle, DT, strategy="dp", trace=False).summary
    assert own.soc_end >= own.soc_start - 0.03  # the rules end near or above their start
    assert optimum.soc_end >= optimum.soc_start - 0.005
    assert optimum.fuel_g <= own.fuel_g + 0.01
    assert optimum.optimum["dp_fuel_per_soc_g"] >= 0.0  # a stored joule never costs fuel to have


def test_the_dp_refuses_a_battery_it_cannot_model():
    # The Volt's pack is a constant-efficiency one (FASTSim's): no Voc, R or A·h for the DP's battery.
    with pytest.raises(InputError, match="battery.model"):
        hevsim.simulate("volt2016", "udds", DT, soc_initial=0.18, strategy="dp")


def test_the_power_splits_dp_prices_the_engines_speed_change():
    """The DP's engine state is the engine's speed (``power_split.engine_states``), one state for
    each distinct speed of the running candidates (the lowest powers, all at idle, share one):
    from the lowest running state, a candidate of high power spins the engine up at its rate
    limit, MG1 drawing the rotating energy, and ends in a faster state; from that candidate's own
    state it holds its speed. Knowing only whether the engine ran, the DP had started both at the
    candidate's speed."""
    from hevsim.components.interpolation import interp1
    from hevsim.jit import called
    from hevsim.optimal.dp import engine_tracking
    from hevsim.powertrains import power_split as ps

    loaded = hevsim.load_vehicle("prius_jpn")
    p, maps, splits = loaded.parameters, loaded.maps, 21
    count, tracked_state, engine_state = engine_tracking(ps)
    states = count(p, maps, splits)
    speeds = [ps.speed_node(p, maps, e, splits) for e in range(1, states)]
    assert 1 < states < splits + 1 and speeds == sorted(set(speeds))  # distinct, rising with power
    evaluate = called(ps.evaluate)
    wheel_rad_s = 12.0 / p[ps.P.WHEEL_RADIUS_M]  # MG1 lets the engine turn from idle to 2660 rpm
    u, cells = np.zeros(len(ps.U)), np.zeros(ps.CELLS, dtype=np.int64)
    ps.candidate(p, maps, wheel_rad_s, 0, 10, splits, u, cells)
    at_line = np.zeros(len(ps.Pt))
    at_line[ps.Pt.ENGINE_SPEED_RAD_S] = interp1(maps.line_power_w, maps.line_speed_rad_s,
                                                1000.0 * u[ps.U.ENGINE_POWER_KW], 0)[0]
    own = engine_state(p, maps, at_line, splits)  # the candidate's own speed's state
    spun = {}
    for e in (1, own):
        state, point = np.zeros(len(ps.S)), np.zeros(len(ps.Pt))
        tracked_state(p, maps, wheel_rad_s, 0, e, splits, u, state)
        assert evaluate(p, maps, wheel_rad_s, 300.0, u, state, DT, point, cells)
        spun[e] = (point[ps.Pt.SPIN_INERTIA_W],
                   point[ps.Pt.ENGINE_SPEED_RAD_S] - state[ps.S.ENGINE_SPEED_BEFORE_RAD_S],
                   engine_state(p, maps, point, splits))
    rate = p[ps.P.ENGINE_SPEED_RATE_RAD_S2]
    assert spun[1][1] == pytest.approx(rate * DT) and spun[1][0] > 1000.0 and 1 < spun[1][2] < own
    assert spun[own][1] == 0.0 and abs(spun[own][0]) < 0.1 * spun[1][0]
    assert spun[own][2] == own  # it ends where it began
