"""DP and ECMS on the shipped series hybrid and power split: the optimum beats every rule, the
DP's optimum survives its replay through the forward model, and every run stays in its window.

At a 1 s step (the DP's stage; the comparison is made at one step for all strategies)."""

import pytest

import hevsim
from hevsim.errors import InputError
from hevsim.optimality import compare

DT = 1.0
CYCLES = ("nycc", "udds", "hwfet")
# How far the DP's optimum moves when its grids are refined: the margin by which a rule may seem to beat it.
GRID_ERROR = 0.005
# The DP's SOC window: each vehicle file's control.soc_low and soc_high.
WINDOW = {"advisor_small_series": (0.4, 0.8), "prius_jpn": (0.45, 0.75)}
# The power split's engine and MG1 spin up and down at a bounded rate, their rotating energy drawn from
# and given back to the battery; the DP tracks only whether the engine runs, so it prices none of that.
SPINNING = "the DP does not track the engine's speed: its replay pays the engine's and MG1's rotating energy"
REPLAY_ABOVE_THE_DP = {("prius_jpn", "nycc"): f"the replay burns 6.0 % more than the DP planned: {SPINNING}",
                       ("prius_jpn", "udds"): f"the replay burns 1.7 % more than the DP planned: {SPINNING}"}


def cases(misses: dict) -> list:
    """Each (vehicle, cycle), a strict xfail where ``misses`` gives the measured reason."""
    return [pytest.param(vehicle, cycle, marks=pytest.mark.xfail(strict=True, reason=misses[vehicle, cycle]))
            if (vehicle, cycle) in misses else pytest.param(vehicle, cycle)
            for vehicle in WINDOW for cycle in CYCLES]


@pytest.mark.parametrize(("vehicle", "cycle"), cases({}))
def test_the_optimum_is_at_most_every_strategy(vehicle, cycle):
    t = compare(vehicle, cycle, DT)
    optimum = t.loc["dp", "fuel_l_per_100km"]
    for strategy, row in t.iterrows():
        assert row.trace_followed, strategy
        assert optimum <= row.fuel_l_per_100km * (1.0 + GRID_ERROR), strategy


@pytest.mark.parametrize(("vehicle", "cycle"), cases(REPLAY_ABOVE_THE_DP))
def test_the_replayed_optimum_is_the_dps_and_keeps_its_window(vehicle, cycle):
    s = hevsim.simulate(vehicle, cycle, DT, strategy="dp", trace=False).summary
    low, high = WINDOW[vehicle]
    assert abs(s.soc_end - s.soc_start) <= 0.005  # charge-sustaining, as the DP's final constraint asks
    assert low <= s.soc_min and s.soc_max <= high
    assert abs(s.energy_balance_residual_j) <= 1e-9 * s.energy_throughput_j
    assert s.fuel_g == pytest.approx(s.optimum["dp_fuel_g"], rel=0.01)


# Adaptive ECMS's s₀ = 2.5 prices a stored joule below what these cars pay to make one (a series
# hybrid's charge all comes through its engine and generator, 1/(η_engine·η_generator) ≈ 3.5): its
# integral term, not a factor tuned to the car, brings it back to charge balance.
WOUND_UP = ("adaptive ECMS ends the power split's UDDS 0.015 above its start: the SOC sits about 0.01 below "
            "its target for most of the cycle, the integral term winds up, and the last acceleration charges 0.03")


@pytest.mark.parametrize("vehicle", ["advisor_small_series", "prius_jpn"])
@pytest.mark.parametrize("strategy", ["ecms", "ecms_tuned"])
def test_ecms_is_charge_sustaining_and_keeps_its_window(vehicle, strategy, request):
    if (vehicle, strategy) == ("prius_jpn", "ecms"):
        request.applymarker(pytest.mark.xfail(strict=True, reason=WOUND_UP))
    s = hevsim.simulate(vehicle, "udds", DT, strategy=strategy, trace=False).summary
    low, high = WINDOW[vehicle]
    assert low <= s.soc_min and s.soc_max <= high
    assert abs(s.soc_end - s.soc_start) <= 0.01


def test_the_dp_refuses_a_battery_it_cannot_model():
    # The Volt's pack is a constant-efficiency one (FASTSim's): no Voc, R or A·h for the DP's battery.
    with pytest.raises(InputError, match="battery.model"):
        hevsim.simulate("volt2016", "udds", DT, soc_initial=0.18, strategy="dp")
