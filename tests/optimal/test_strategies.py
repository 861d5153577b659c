"""DP and ECMS on the shipped IMA hybrid: the optimum beats every rule, ECMS comes near it, the
DP's optimum survives its replay through the forward model, and every run stays in its window.

At a 1 s step (the DP's stage; the comparison is made at one step for all strategies)."""

import json

import numpy as np
import pytest

import hevsim
from hevsim.cli import main
from hevsim.errors import InputError
from hevsim.optimal import TUNED_SOC_TOLERANCE, UnbalancedChargeWarning
from hevsim.optimality import compare, optimisable_hybrids

VEHICLE = "insight2000"  # the tests below but the last few, which name their own
DT = 1.0
CYCLES = ("nycc", "udds", "hwfet", "us06")
# How far the DP's optimum moves when its SOC and torque grids are refined (benchmarks/dp.py's
# convergence table: under 0.5 %): the margin by which a rule may seem to beat it.
GRID_ERROR = 0.005


@pytest.fixture(scope="module", params=CYCLES)
def table(request):
    return request.param, compare(VEHICLE, request.param, DT)


def test_the_optimum_is_at_most_every_strategy(table):
    cycle, t = table
    optimum = t.loc["dp", "fuel_l_per_100km"]
    for strategy, row in t.iterrows():
        assert row.trace_followed, (cycle, strategy)
        assert optimum <= row.fuel_l_per_100km * (1.0 + GRID_ERROR), (cycle, strategy)


def test_adaptive_ecms_within_5_percent_of_the_optimum(table):
    cycle, t = table
    assert t.loc["ecms", "gap_to_dp_percent"] <= 5.0, cycle


# ECMS keeps the car's minimum on and off times and stops the engine only where the car's rules
# would (``ima_hybrid.may_stop``): chosen step by step, it stopped the engine on light
# decelerations for a step's saving, and the crank then stood through the braking that followed,
# unable to regenerate (tuned ECMS was 3.5 % above the DP on NYCC and 3.4 % on UDDS).


def test_tuned_ecms_within_3_percent_of_the_optimum(table):
    cycle, t = table
    assert t.loc["ecms_tuned", "gap_to_dp_percent"] <= 3.0, cycle


@pytest.mark.parametrize("cycle", CYCLES)  # 7 US06 steps are beyond the Insight
def test_the_replayed_optimum_is_the_dps_and_keeps_its_window(cycle):
    result = hevsim.simulate(VEHICLE, cycle, DT, strategy="dp", trace=False)
    s = result.summary
    assert s.fuel_g == pytest.approx(s.optimum["dp_fuel_g"], rel=0.01)  # the bound on the replay
    assert abs(s.soc_end - s.soc_start) <= 0.005  # charge-sustaining, as the DP's final constraint asks
    assert 0.2 <= s.soc_min and s.soc_max <= 0.8  # insight2000.json's window
    assert abs(s.energy_balance_residual_j) <= 1e-9 * s.energy_throughput_j


# Adaptive ECMS's target falls with the car's kinetic energy (``guided.kinetic_credit``): with a
# fixed target, the last deceleration regenerated after the feedback could act, and HWFET ended
# 0.018 above its start, US06 0.013.
@pytest.mark.parametrize("strategy", ("ecms", "ecms_tuned"))
@pytest.mark.parametrize("cycle", CYCLES)
def test_ecms_is_charge_sustaining_and_keeps_its_window(strategy, cycle):
    s = hevsim.simulate(VEHICLE, cycle, DT, strategy=strategy, trace=False).summary
    assert abs(s.soc_end - s.soc_start) <= 0.01
    assert 0.2 <= s.soc_min and s.soc_max <= 0.8


def test_adaptive_ecms_holds_back_the_charge_braking_would_store():
    # insight2000 at 20 m/s, a quarter of its braking's kinetic energy stored so far: the target
    # falls by that share of ½·M_eff·v² as SOC, ΔSOC = E/(3600·C·Voc).
    from hevsim.optimal import guided
    from hevsim.powertrains import ima_hybrid
    from hevsim.powertrains.loop import vehicle_effective_mass

    vehicle = hevsim.load_vehicle(VEHICLE)
    p, maps, P, S = vehicle.parameters, vehicle.maps, ima_hybrid.P, ima_hybrid.S
    credit, g = guided.kinetic_credit(ima_hybrid), guided.guide(maps, np.zeros(1, dtype=np.int64), DT, 21)
    state, cells = ima_hybrid.initial_state(p, 20.0), np.zeros(ima_hybrid.CELLS, dtype=np.int64)
    wheel_speed = 20.0 / p[P.WHEEL_RADIUS_M]
    assert credit(p, g, wheel_speed, state, cells) == 0.0  # before the car first brakes: no share known
    g.clock[guided.KINETIC_J], g.clock[guided.STORED_J] = 1.0e5, 2.5e4
    open_circuit_v = ima_hybrid.battery_state(p, maps, state[S.SOC], cells)[0]
    expected = 0.25 * 0.5 * vehicle_effective_mass(p) * 20.0**2 / (3600.0 * p[P.BATTERY_CAPACITY_AH] * open_circuit_v)
    assert credit(p, g, wheel_speed, state, cells) == pytest.approx(expected, rel=1e-12)
    assert 0.005 < expected < 0.05  # about 0.015 of this pack's SOC
    assert credit(p, g, 0.0, state, cells) == 0.0  # at rest nothing is left to brake


def test_adaptive_ecms_measures_its_recuperation_share_on_the_runs_own_braking():
    # The share's two sums against the loop's own totals, on UDDS (level): the kinetic energy the
    # car gives up while its wheels brake is their braking energy plus the road load's over the same
    # pieces; the chemical energy stored meanwhile is less than what the terminals took in.
    import importlib

    from hevsim import optimal
    from hevsim.optimal import guided
    from hevsim.powertrains import ima_hybrid

    run = importlib.import_module("hevsim.simulate")
    vehicle, cycle = hevsim.load_vehicle(VEHICLE), hevsim.load_cycle("udds")
    parameters, prepared = run.run_parameters(vehicle, None, None, None), run.prepared_cycle(cycle, DT)
    state = ima_hybrid.initial_state(parameters, prepared.uniform.speed_mps[0])

    def trial(loops, maps, trace):
        return run.run_whole(loops, ima_hybrid.DECLARATION, parameters, maps, prepared, DT, state.copy(),
                             np.zeros(ima_hybrid.CELLS, dtype=np.int64), trace)

    loops, g, _ = optimal.loops_and_maps("ecms", vehicle, parameters, prepared, DT, trial)
    totals, _ = trial(loops, g, False)
    s = run.summary_of(totals, vehicle, parameters, cycle, prepared, DT, parameters[ima_hybrid.P.SOC_INITIAL])
    kinetic_j, stored_j = g.clock[guided.KINETIC_J], g.clock[guided.STORED_J]
    assert s.wheel_energy_braking_j < kinetic_j < 2.0 * s.wheel_energy_braking_j
    assert 0.0 < stored_j < s.energy_regen_braking_j
    assert 0.1 < stored_j / kinetic_j < 0.5  # the share that comes back: 0.20 (2.06 MJ given up, 0.42 MJ stored)


def test_ecms_stops_the_imas_engine_only_where_the_cars_rules_would():
    # insight2000.json: engine off below 4.5 m/s decelerating; idle 94 rad/s; overall ratios 3.53 in 3rd and 2.28
    # in 5th, so the crank turns at idle at 7.3 and 11.3 m/s.
    from hevsim.powertrains import ima_hybrid

    vehicle = hevsim.load_vehicle(VEHICLE)
    p, maps = vehicle.parameters, vehicle.maps
    r = p[ima_hybrid.DECLARATION.P.WHEEL_RADIUS_M]
    assert ima_hybrid.may_stop(p, maps, 0.0, 0.0, 0)  # at rest
    assert not ima_hybrid.may_stop(p, maps, 10.0 / r, -50.0, 2)  # braking at 10 m/s in 3rd: the crank turns
    assert not ima_hybrid.may_stop(p, maps, 3.0 / r, 20.0, 0)  # asked to drive
    assert ima_hybrid.may_stop(p, maps, 3.0 / r, -50.0, 0)  # braking below 4.5 m/s
    assert ima_hybrid.may_stop(p, maps, 10.0 / r, -50.0, 4)  # 10 m/s in 5th: the crank would turn below idle


def test_adaptive_ecms_never_draws_the_battery_into_the_brakes():
    """Down a 5 % hill for ten minutes at 54 km/h, then as long on the flat: the SOC above its
    target for minutes had wound the factor below zero, and the car assisted through 52 steps
    of friction braking (441 kJ), 18.8 % above the DP; the factor's floor keeps a stored joule
    worth more than nothing, and the integral stops winding there."""
    speed = np.concatenate([[0.0], np.linspace(0.0, 15.0, 10), np.full(1400, 15.0), np.linspace(15.0, 0.0, 10), [0.0]])
    grade = np.where(np.arange(speed.size) < 611, -0.05, 0.0)
    hill = hevsim.DriveCycle("hill", np.arange(speed.size, dtype=float), speed, grade)
    trace = hevsim.simulate(VEHICLE, hill, DT, strategy="ecms").trace
    assert not ((trace.motor_torque_nm > 0.0) & (trace.friction_brake_loss_w > 100.0)).any()
    assert compare(VEHICLE, hill, DT).loc["ecms", "gap_to_dp_percent"] <= 5.0  # the floor for A-ECMS


@pytest.mark.parametrize("strategy", ["ecms", "ecms_tuned"])
def test_ecms_keeps_a_restart_above_the_floor(strategy):
    """From SOC 0.201 adaptive ECMS had left the engine stopped at rest below the floor's restart
    reserve, and its restart took UDDS to 0.19955 (the floor 0.2); the car's own rules run it there."""
    summary = hevsim.simulate(VEHICLE, "udds", DT, soc_initial=0.201, strategy=strategy, trace=False).summary
    assert summary.soc_min >= 0.2 - 1e-9


def test_a_cycle_that_goes_nowhere_is_compared_in_grams():
    """A minute parked: no fuel per distance, so the gaps (they had all read nan) are of the grams
    burnt, each brought to the SOC it started at."""
    parked = hevsim.DriveCycle("parked", np.arange(61.0), np.zeros(61))
    table = compare(VEHICLE, parked, DT)
    grams = table["fuel_g_at_start_soc"]
    np.testing.assert_allclose(table["gap_to_dp_percent"], 100.0 * (grams / grams["dp"] - 1.0))
    assert np.isfinite(table["gap_to_dp_percent"]).all()


def test_a_trace_beyond_the_car_is_reported_not_hidden():
    # The Insight cannot keep to WVU 5-peak's steepest accelerations: the DP counts those steps
    # and the replay shows the car falling behind.
    s = hevsim.simulate(VEHICLE, "wvu_5peak", DT, strategy="dp", trace=False).summary
    assert s.optimum["dp_steps_beyond_the_car"] > 0
    assert not s.trace_followed


def test_an_optimiser_for_a_car_it_cannot_drive_is_a_clear_error():
    with pytest.raises(InputError, match="powertrain.kind"):
        hevsim.simulate("leaf2016", "udds", DT, strategy="dp")
    with pytest.raises(InputError, match="strategy"):
        hevsim.simulate(VEHICLE, "udds", DT, strategy="best")


def test_cli_returns_the_optimum_with_its_soc_end(capsys):
    assert main(["run", "--vehicle", VEHICLE, "--cycle", "udds", "--dt", "1", "--strategy", "dp",
                 "--format", "json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["strategy"] == "dp" and out["optimum"]["dp_fuel_g"] > 0 and 0.59 < out["soc_end"] < 0.61


def test_cli_compares_with_the_optimum(capsys):
    assert main(["run", "--vehicle", VEHICLE, "--cycle", "nycc", "--dt", "1", "--compare-optimal"]) == 0
    out = capsys.readouterr().out
    assert "honda_ima" in out and "gap to DP" in out
    assert main(["run", "--vehicle", VEHICLE, "--cycle", "ftp75", "--strategy", "dp"]) == 2


def test_a_batch_gives_each_variant_its_own_optimum():
    overrides = {"chassis.mass_kg": [900.0, 1000.0, 1100.0]}
    batch = hevsim.simulate_batch(VEHICLE, "udds", overrides, DT, strategy="dp")
    one = hevsim.simulate(hevsim.variant(VEHICLE, overrides, 2), "udds", DT, strategy="dp", trace=False).summary
    assert batch["fuel_g"].iloc[2] == one.fuel_g and batch["optimum.dp_fuel_g"].iloc[2] == one.optimum["dp_fuel_g"]
    assert batch["optimum.dp_fuel_g"].is_monotonic_increasing  # a heavier car needs more fuel, at its optimum too
    assert (batch["strategy"] == "dp").all()


def test_the_study_compares_every_hybrid_the_dp_can_model():
    # A plug-in's constant-efficiency battery (volt2016) has no charge in A·h for the DP to count,
    # and is left out rather than failing.
    names = optimisable_hybrids(hevsim.list_vehicles())
    assert "volt2016" not in names and {"insight2000", "thesis", "prius_jpn", "advisor_small_series"} <= set(names)


@pytest.mark.parametrize("vehicle", optimisable_hybrids(hevsim.list_vehicles()))
def test_the_studys_optimality_table_runs_for_every_hybrid_it_names(vehicle):
    short = hevsim.load_cycle("udds").segment(0.0, 120.0, name="udds_120s")
    assert compare(vehicle, short, DT).index[-1] == "dp"


@pytest.mark.parametrize("vehicle", ["insight2000", "prius_jpn", "advisor_small_series"])
@pytest.mark.parametrize("strategy", ["dp", "ecms"])
def test_no_loss_is_negative_at_any_step_of_an_optimised_run(vehicle, strategy):
    trace = hevsim.simulate(vehicle, "udds", DT, strategy=strategy).trace
    for column in (c for c in trace.columns if c.endswith("_loss_w")):
        assert trace[column].min() >= -1e-6, (column, trace[column].min())


def test_a_dynamic_programme_too_large_for_memory_is_refused_before_it_is_made(monkeypatch):
    """UDDS at a 1 ms step would need 14.8 GB of tables (about 10 kB a step): the limit,
    HEVSIM_MAX_DP_GB (4 GB unset), is checked before any is made. At 1 GB, a 10 ms step (1.5 GB)."""
    monkeypatch.setenv("HEVSIM_MAX_DP_GB", "1")
    with pytest.raises(hevsim.InputError) as error:
        hevsim.simulate("insight2000", "udds", 0.01, strategy="dp", trace=False)
    assert "dynamic programme: steps of 0.01 s: expected a dynamic programme within 1 GB" in str(error.value)
    assert "HEVSIM_MAX_DP_GB" in str(error.value)


def test_tuned_ecms_says_when_no_factor_balances_the_charge():
    """On a steady cruise the choice is all or nothing: no constant factor ends it at its
    initial SOC (the Insight ends 0.044 short at s = 2.5978, 0.19 over just below), and the run
    had said nothing of it."""
    speed = np.concatenate([[0.0], np.linspace(0.0, 20.0, 15), np.full(600, 20.0), np.linspace(20.0, 0.0, 15), [0.0]])
    cruise = hevsim.DriveCycle("cruise", np.arange(speed.size, dtype=float), speed)
    with pytest.warns(UnbalancedChargeWarning, match="no constant equivalence factor ends cruise"):
        summary = hevsim.simulate(VEHICLE, cruise, DT, strategy="ecms_tuned", trace=False).summary
    assert summary.optimum["soc_balance_error"] == pytest.approx(summary.soc_end - summary.soc_start)
    assert abs(summary.optimum["soc_balance_error"]) > TUNED_SOC_TOLERANCE
