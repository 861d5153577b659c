"""Charge-sustaining fuel economy (SAE J1711-style) and the EPA test procedures."""

from __future__ import annotations

import warnings
from types import SimpleNamespace
from typing import NamedTuple

import numpy as np
import pytest

import hevsim
from hevsim import procedures
from hevsim.results import fuel_economy
from hevsim.units import L_PER_US_GALLON, M_PER_MILE


@pytest.mark.parametrize("vehicle", ["thesis", "insight2000"])
@pytest.mark.parametrize("cycle", ["nycc", "udds", "hwfet"])
def test_soc_correction_ends_within_its_tolerance(vehicle, cycle):
    """J1711: |net battery energy| ≤ 1 % of the fuel energy in the charge-balanced run."""
    test = procedures.single_cycle(vehicle, cycle, trace=False)
    balanced = test.balanced[0].summary
    assert test.correction.method == "charge_balanced"
    assert abs(balanced.energy_balance_j["battery_chemical_j"]) <= 0.01 * balanced.fuel_energy_j


@pytest.mark.parametrize("vehicle", ["thesis", "insight2000"])
@pytest.mark.parametrize("cycle", ["udds", "hwfet", "nycc"])
def test_corrected_fuel_does_not_depend_on_the_initial_soc(vehicle, cycle):
    """Starting at SOC 0.25, 0.5, 0.6 or 0.7, the corrected fuel agrees within 1 % (the thesis
    set's NYCC, settled at its floor, had read 3 % apart through a probe's far slope)."""
    fuels = [procedures.single_cycle(vehicle, cycle, soc_initial=soc, trace=False).fuel_l_soc_corrected
             for soc in (0.25, 0.5, 0.6, 0.7)]
    assert max(fuels) / min(fuels) - 1.0 <= 0.01


def test_raw_fuel_does_depend_on_the_initial_soc():
    """The correction has work to do: raw figures from different SOCs differ by more than 1 %."""
    raw = [procedures.single_cycle("thesis", "hwfet", soc_initial=soc, trace=False).fuel_l for soc in (0.5, 0.7)]
    assert max(raw) / min(raw) - 1.0 > 0.01


def test_correction_lands_between_the_last_repetitions():
    """The figure at zero net energy lies within the span of the two repetitions around it, for
    a charge-sustaining hybrid (the `thesis` set's rules never charge from the engine: its SOC
    settles at the window's floor, where fuel is no longer linear in the net battery energy)."""
    test = procedures.single_cycle("insight2000", "nycc", trace=False)
    assert test.correction.repetitions >= 2
    last = test.balanced[0].summary.fuel_l
    assert test.fuel_l_soc_corrected == pytest.approx(last, rel=0.02)


def test_a_swinging_soc_is_balanced_by_searching_its_start():
    """advisor_small_series's thermostat swings its SOC through its whole 0.4-0.8 window over
    several UDDS: repeating from each end SOC never settles (after 12 repetitions the net
    battery energy is 11 % of the fuel's), so the start SOC of a balanced run is searched for
    between the repetitions that bracket balance."""
    test = procedures.single_cycle("advisor_small_series", "udds", trace=False)
    assert test.correction.searched and test.correction.method == "charge_balanced"
    assert test.correction.repetitions <= procedures.MAX_REPETITIONS + procedures.MAX_SEARCH_RUNS + 2
    balanced = test.balanced[0].summary
    assert abs(balanced.energy_balance_j["battery_chemical_j"]) <= 0.01 * balanced.fuel_energy_j
    assert balanced.soc_start == pytest.approx(test.correction.soc_initial, abs=1e-12)


def test_a_settling_soc_needs_no_search():
    """Where repeating settles (the Insight on UDDS), no search is made."""
    assert not procedures.single_cycle("insight2000", "udds", trace=False).correction.searched


def test_ftp_weighting_reproduces_a_hand_computed_case():
    """40 CFR 600.113: gal/mi = 0.43·(Yc+Ys)/(Dc+Ds) + 0.57·(Yh+Ys)/(Dh+Ds).

    Cold 0.2 gal over 3.6 mi, stabilised 0.15 gal over 3.9 mi, hot 0.18 gal over 3.6 mi:
    0.43·0.35/7.5 + 0.57·0.33/7.5 = 0.020066 + 0.02508 = 0.045148 gal/mi → 22.150 mpg.
    """
    fuel_l = [0.2 * L_PER_US_GALLON, 0.15 * L_PER_US_GALLON, 0.18 * L_PER_US_GALLON]
    distance_m = [3.6 * M_PER_MILE, 3.9 * M_PER_MILE, 3.6 * M_PER_MILE]
    l_per_100km, mpg = procedures.ftp_weighted(fuel_l, distance_m)
    assert mpg == pytest.approx(1.0 / (0.43 * 0.35 / 7.5 + 0.57 * 0.33 / 7.5), rel=1e-12)
    assert mpg == pytest.approx(22.150, abs=1e-3)
    assert l_per_100km * mpg == pytest.approx(100 * L_PER_US_GALLON / (M_PER_MILE / 1000), rel=1e-12)


def test_a_hybrids_ftp_weighting_reproduces_a_hand_computed_case():
    """40 CFR 600.115-11(c), SAE J1711: a hybrid's four bags, gal/mi = 0.43·(Y₁+Y₂)/(D₁+D₂) +
    0.57·(Y₃+Y₄)/(D₃+D₄). Bags of 0.2, 0.15, 0.18 and 0.05 gal over 3.6, 3.9, 3.6 and 3.9 mi:
    0.43·0.35/7.5 + 0.57·0.23/7.5 = 0.020067 + 0.017480 = 0.037547 gal/mi → 26.633 mpg."""
    fuel_l = [gallons * L_PER_US_GALLON for gallons in (0.2, 0.15, 0.18, 0.05)]
    distance_m = [miles * M_PER_MILE for miles in (3.6, 3.9, 3.6, 3.9)]
    _, mpg = procedures.ftp_weighted(fuel_l, distance_m)
    assert mpg == pytest.approx(26.633, abs=1e-3)


@pytest.mark.parametrize(("vehicle", "bags"), [("insight2000", 4), ("advisor_small_conventional", 3)])
def test_ftp75_phases_follow_the_regulation(vehicle, bags):
    """40 CFR 86.130 and 600.115-11(c): bag 1 cold, bag 2, a soak, bag 1 hot; and for a hybrid
    bag 2 again, from where the hot bag left it (its own stabilised phase, not the cold half's)."""
    test = procedures.ftp75(vehicle, trace=False)
    durations = [r.summary.duration_s for r in test.raw]
    assert durations == pytest.approx([505.0, 864.0, 505.0, 864.0][:bags], abs=0.11)
    cold, stabilised, hot, *hot_stabilised = (r.summary for r in test.raw)
    assert cold.engine_temperature_start_c == pytest.approx(25.0)
    assert hot.engine_temperature_start_c < stabilised.engine_temperature_end_c  # cooled in the soak
    assert hot.engine_temperature_start_c > 80.0                                  # ... but only a little
    assert cold.cold_engine_extra_fuel_g > 0.0 and cold.fuel_g > hot.fuel_g
    for bag in hot_stabilised:
        assert bag.soc_start == hot.soc_end and bag.engine_temperature_start_c == hot.engine_temperature_end_c


def test_a_hybrids_ftp_does_not_count_one_stabilised_bag_twice():
    """The series hybrid's thermostat runs its genset in one stabilised bag and not the other: the
    3-bag weighting had counted bag 2's charging in both halves, 9.4 L/100 km against its UDDS's
    6.33. Its four bags give a figure within 5 % of a charge-balanced UDDS's."""
    ftp = procedures.ftp75("advisor_small_series", trace=False).fuel_l_per_100km_soc_corrected
    udds = procedures.single_cycle("advisor_small_series", "udds", trace=False).fuel_l_per_100km_soc_corrected
    assert ftp == pytest.approx(udds, rel=0.05)


def test_ftp75_corrected_figure_does_not_depend_on_the_initial_soc():
    """The line to zero net energy runs through two repetitions both within J1711's 1 %: from
    SOC 0.2 it had run through one 5.6 % off, and read 0.7 % below the default start's figure."""
    figures = [procedures.ftp75("insight2000", trace=False, soc_initial=soc).fuel_l_per_100km_soc_corrected
               for soc in (0.2, 0.6, 0.8)]
    assert max(figures) / min(figures) - 1.0 <= 0.001


def test_repetitions_count_every_run_once(monkeypatch):
    """``SocCorrection.repetitions`` is the number of runs the balancing made, its probe too (it
    had left the probe out)."""
    starts, original = [], procedures.simulate

    def counted(*args, **kwargs):
        starts.append(kwargs.get("soc_initial"))
        return original(*args, **kwargs)

    monkeypatch.setattr(procedures, "simulate", counted)
    test = procedures.single_cycle("thesis", "nycc", trace=False, soc_initial=0.2)  # settled at its floor: probed
    assert test.correction.probed and test.correction.repetitions == len(starts)


def test_warm_up_costs_fuel_on_the_ftp75():
    cold = procedures.ftp75("insight2000", trace=False)
    warm = procedures.ftp75("insight2000", warm_up_model=False, trace=False)
    assert cold.mpg_us_soc_corrected < warm.mpg_us_soc_corrected


@pytest.mark.parametrize("vehicle, thermostat_c", [("fusion2012", 85.0), ("advisor_small_conventional", 96.0)])
def test_a_conventional_cars_ftp75_starts_its_engine_cold(vehicle, thermostat_c):
    """fusion2012 has FASTSim's calibrated warm-up model, advisor_small_conventional ADVISOR's
    generic one. Nothing a conventional car's driver or gearbox does depends on the engine's
    temperature, so bag 1 asks the same of it cold and hot: the cold bag burns the hot bag's fuel
    plus its cold engine's extra, and no more. Energy still balances to round-off; the engine
    always warm, the test reads higher."""
    test = procedures.ftp75(vehicle, trace=False)
    cold, stabilised, hot = (r.summary for r in test.raw)
    assert cold.engine_temperature_start_c == pytest.approx(25.0)
    assert 25.0 < cold.engine_temperature_end_c <= stabilised.engine_temperature_end_c == thermostat_c
    assert 25.0 < hot.engine_temperature_start_c < thermostat_c  # cooled in the soak
    assert cold.cold_engine_extra_fuel_g > 0.01 * cold.fuel_g
    assert cold.fuel_g - cold.cold_engine_extra_fuel_g == pytest.approx(hot.fuel_g - hot.cold_engine_extra_fuel_g,
                                                                         rel=1e-12)
    assert abs(cold.energy_balance_residual_j) <= 1e-9 * cold.energy_throughput_j
    assert test.mpg_us < procedures.ftp75(vehicle, warm_up_model=False, trace=False).mpg_us


def test_hwfet_epa_starts_warm_from_its_preconditioning_run():
    test = procedures.hwfet_epa("insight2000", trace=False)
    assert test.summary.engine_temperature_start_c > 90.0
    assert test.summary.cycle == "hwfet"


def test_fuel_economy_of_numbers_and_of_arrays_agree_also_where_undefined() -> None:
    """1 L over 100 km is 1 L/100 km and 235.215 US mpg (3.785411784 L/gal, 1609.344 m/mi);
    no distance: both undefined (NaN); no fuel: infinite mpg."""
    fuel, distance = [1.0, 0.5, 0.0, 0.0], [1e5, 0.0, 1000.0, 0.0]
    rows = [fuel_economy(f, d) for f, d in zip(fuel, distance, strict=True)]
    columns = fuel_economy(np.array(fuel), np.array(distance))
    np.testing.assert_allclose(rows[0], (1.0, 235.2145833), rtol=1e-9)
    np.testing.assert_array_equal(np.array(rows).T, np.array(columns))
    assert np.isnan(rows[1]).all() and np.isnan(rows[3]).all() and rows[2] == (0.0, np.inf)


def test_a_correction_never_moves_fuel_more_than_its_net_energy_could_buy():
    """insight2000 with Cd 0.29 drains 138 kJ per HWFET whatever its SOC (Honda's charge rule
    does not steer it there): the last repetitions and a probe all draw the same net energy, and
    a line through them put the highway test at 76.6 mpg against 90.0 raw. A correction moves
    the fuel's energy by at most the net battery energy over a 20 % engine-and-charging
    efficiency, below any hybrid's (``procedures.MOST_FUEL_PER_BATTERY_J``)."""
    from hevsim import calibration

    car = calibration.varied(hevsim.load_vehicle("insight2000"), ("chassis.drag_coefficient",), [0.29])
    test = procedures.hwfet_epa(car, trace=False)
    balanced_j = procedures.fuel_energy_j(test.balanced)
    corrected_j = balanced_j * test.fuel_l_soc_corrected / sum(r.summary.fuel_l for r in test.balanced)
    assert abs(corrected_j - balanced_j) <= abs(test.correction.net_battery_energy_j) / 0.2 * (1 + 1e-9)


@pytest.mark.parametrize("vehicle, has_mpg", [("advisor_small_series", True), ("leaf2016", False)])
def test_the_studys_fleet_row_gives_mpg_wherever_its_corrected_figure_burns_fuel(vehicle, has_mpg):
    """The series car's raw UDDS burns nothing (its engine never starts from SOC 0.7), but its
    SOC-corrected figure does: the row gives that figure's mpg; a BEV's has none (not infinity)."""
    from hevsim import study

    row = study.fleet_row(vehicle, procedures.single_cycle(vehicle, "udds", trace=False))
    assert (row["mpg"] is not None) == has_mpg
    if has_mpg:
        assert row["mpg"] * row["L/100 km"] == pytest.approx(100 * L_PER_US_GALLON / (M_PER_MILE / 1000), rel=1e-12)


@pytest.mark.parametrize("vehicle", ["advisor_small_series", "prius_jpn", "volt2016"])
@pytest.mark.parametrize("test_name", ["ftp75", "hwfet_epa"])
def test_the_epa_tests_run_every_hybrid_without_a_warm_up_model(vehicle, test_name):
    """The EPA tests start the IMA's engine cold; a hybrid without a warm-up model runs them warm,
    charge-balanced like any other, and a plug-in's raw test, charge-depleting from full, may
    burn no fuel at all (an infinite raw mpg, not an error)."""
    test = procedures.TESTS[test_name](vehicle, trace=False)
    assert test.correction.method == "charge_balanced"
    assert np.isfinite(test.mpg_us_soc_corrected) and test.mpg_us_soc_corrected > 0.0
    assert test.mpg_us > 0.0


def test_no_fuel_burnt_gives_no_corrected_figure(tmp_path) -> None:
    """A hybrid that burns nothing while drawing on its battery has no line to what balance costs:
    its corrected figure had read 0 L/100 km (inf mpg), with a divide-by-zero warning."""
    udds = hevsim.load_cycle("udds")
    start = hevsim.DriveCycle("udds_start", udds.time_s[:121], udds.speed_mps[:121])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        test = procedures.single_cycle("advisor_small_series", start, trace=False)
    assert test.fuel_l == 0.0 and test.mpg_us == np.inf
    assert np.isnan(test.fuel_l_per_100km_soc_corrected) and np.isnan(test.mpg_us_soc_corrected)


def test_a_bevs_battery_energy_is_no_share_of_fuel() -> None:
    """The Leaf draws 0.21 kWh on NYCC and burns nothing: its correction had read a share of fuel of 0 (balanced)."""
    test = procedures.single_cycle("leaf2016", "nycc", trace=False)
    assert test.correction.net_battery_energy_j > 0.0 and np.isnan(test.correction.net_battery_share_of_fuel)


def test_a_multi_phase_tests_record_names_its_vehicle_as_a_single_cycles_does() -> None:
    """The FTP-75's JSON had carried its vehicle, kind and step only in its phases: a script reading a run's
    vehicle_name met a KeyError on this test alone."""
    record, single = procedures.ftp75("fusion2012", trace=False).to_dict(), procedures.hwfet_epa("fusion2012").to_dict()
    for key in ("vehicle_name", "powertrain_kind", "dt_s"):
        assert record[key] == single[key] == record["phases"][0][key], key
    assert record["cycle"] == "ftp75"


def descent() -> hevsim.DriveCycle:
    """600 s at 15 m/s (reached at 1 m/s²) down a 5 % grade."""
    time = np.arange(601.0)
    return hevsim.DriveCycle("descent", time, np.minimum(time, 15.0), grade=np.full(601, -0.05))


def test_a_car_that_burns_nothing_and_ends_where_it_began_is_balanced() -> None:
    """The series hybrid rolls down on its brakes and full battery, and ends where it began to
    3 J of its 12 MJ: charge-balanced at 0 L/100 km, not "not converged"."""
    test = procedures.single_cycle("advisor_small_series", descent(), trace=False, soc_initial=0.95)
    assert test.correction.method == "charge_balanced"
    assert test.fuel_l_per_100km_soc_corrected == 0.0


def test_no_line_to_balance_gives_no_corrected_figure() -> None:
    """The thesis set draws the same 36 kJ in every repetition of the descent: no line to balance,
    and no repetition within 1 %. The raw figure had been passed off as the corrected one."""
    test = procedures.single_cycle("thesis", descent(), trace=False)
    assert test.correction.method == "not_converged"
    assert np.isnan(test.fuel_l_per_100km_soc_corrected)


class Repetition(NamedTuple):
    summary: SimpleNamespace


def cycling_run(soc: float) -> tuple:
    """A thermostat whose test moves the SOC by 0.2 down from 0.6 up, 0.05 down between 0.48 and
    0.6, and charges it 0.25 up below 0.48: from 0.7 it cycles 0.7 → 0.5 → 0.45 → 0.7, no test is
    balanced (net 5 % of the fuel at least), and the net energy jumps across balance at 0.48."""
    change = -0.2 if soc >= 0.6 else -0.05 if soc >= 0.48 else 0.25
    return (Repetition(SimpleNamespace(soc_start=soc, soc_end=soc + change, fuel_energy_j=2e7, energy_throughput_j=4e7,
                                       energy_balance_j={"battery_j": -1e7 * change})),)


def test_a_cycle_of_tests_that_brings_the_soc_back_is_balanced() -> None:
    """Where no start SOC gives a balanced test (Brent's method closes on the jump at 0.48), the
    cycle the repetitions settled into is: its three tests together end where they began.
    advisor_small_series's FTP-75 settled so (0.726 → 0.515 → 0.482 → 0.726), and read "not
    converged" from the jump's sides, +1.1 % and −9.4 % of the fuel, at 5.96 L/100 km."""
    repetitions, corr = procedures.charge_balance(cycling_run, 0.7, (0.2, 0.95))
    assert corr.searched and corr.method == "charge_balanced" and corr.cycle == 3
    assert [r.summary.soc_start for r in repetitions[-1]] == pytest.approx([0.7, 0.5, 0.45])
    assert abs(corr.net_battery_energy_j) <= 1e-6 and corr.soc_initial == pytest.approx(0.7)


def test_a_cycle_of_ftps_weighs_each_bag_summed_over_its_tests() -> None:
    """Two four-bag tests one after another weigh as one whose bags hold both tests' fuel and distance."""
    fuel, distance = [1.0, 0.0, 0.5, 2.0, 0.0, 3.0, 1.0, 0.0], [5.8e3, 6.2e3] * 4
    summed = [1.0, 3.0, 1.5, 2.0], [11.6e3, 12.4e3] * 2
    assert procedures.ftp_weighted(fuel, distance) == pytest.approx(procedures.ftp_weighted(*summed))


def test_a_probe_for_the_slope_starts_inside_the_window() -> None:
    """A car settled 0.03 above its floor stores the same every repetition; the probe for the
    correction's slope, from a lower SOC, had started 0.05 below, outside the window, and been
    refused."""
    starts = []

    def run(soc: float) -> tuple:
        starts.append(soc)
        return (Repetition(SimpleNamespace(soc_start=soc, soc_end=soc, fuel_energy_j=1e4, energy_throughput_j=2e4,
                                           energy_balance_j={"battery_j": -1e3})),)

    procedures.charge_balance(run, 0.23, (0.2, 0.95))
    assert starts[-1] == 0.2 and min(starts) == 0.2
