"""SAE J2841's fleet utility factor (hevsim.plugin), against its closed form at its own points; the
plug-in test refused for a car not charged from the grid; its charge-depleting cycles, each counted
once, until the engine starts or a cap; and a plug-in run's energy from the wall."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import hevsim
from hevsim import plugin
from hevsim.errors import InputError
from hevsim.plugin import fleet_utility_factor, plugin_test
from hevsim.units import J_PER_KWH, M_PER_MILE

from ..helpers import in_process

ND_M = 399.0 * M_PER_MILE  # SAE J2841 SEP2010 Table 2: the fleet fit's normalising distance


def test_no_range_no_electric_share() -> None:
    assert fleet_utility_factor(0.0) == 0.0


def test_at_the_normalising_distance_the_fit_sums_its_coefficients() -> None:
    """UF(ND) = 1 − exp(−(10.52 − 7.282 − 26.37 + 79.08 − 77.36 + 26.07)) = 1 − e^−4.658."""
    assert fleet_utility_factor(ND_M) == pytest.approx(1.0 - math.exp(-4.658), rel=1e-12)


def test_rises_with_range_over_the_fits_domain() -> None:
    """Over 0-400 mi, where the fit holds, more range is never a smaller share of the driving."""
    values = [fleet_utility_factor(d) for d in np.linspace(0.0, ND_M, 400)]
    assert np.all(np.diff(values) > 0.0) and values[-1] < 1.0


@pytest.mark.parametrize("vehicle", ["prius_jpn", "advisor_small_series", "insight2000", "leaf2016", "fusion2012"])
def test_a_plugin_test_of_a_car_not_charged_from_the_grid_is_refused(vehicle: str) -> None:
    """No electric range or UF-weighted figure for a hybrid without a charger (or a car without an
    engine): one line naming the file and the key, not a figure made of its charge-sustaining run."""
    with pytest.raises(InputError) as raised:
        plugin_test(vehicle, "udds")
    assert raised.value.field == "charger" and "\n" not in str(raised.value)


def test_a_run_that_ends_more_charged_than_it_began_needs_nothing_from_the_wall(capsys) -> None:
    """volt2016 from SOC 0.18 on UDDS: its genset stores 0.405 kWh net in the cells. The wall energy
    restores what the cells gave, max(E_cells, 0)/η: none here. It had read −0.479 kWh
    (−3.99 kWh/100 km), the stored energy divided by the charger's and the cells' efficiency, which
    credits more than the cells took in. The summary, its JSON and its table say 0."""
    s = hevsim.simulate("volt2016", "udds", soc_initial=0.18, trace=False).summary
    assert s.energy_balance_j["battery_chemical_j"] < -0.4 * J_PER_KWH
    assert s.wall_energy_j == 0.0 and s.wall_kwh_per_100km == 0.0 and s.wall_wh_per_mile == 0.0
    args = ["run", "--vehicle", "volt2016", "--cycle", "udds", "--soc-initial", "0.18"]
    code, out, err = in_process([*args, "--format", "json"], capsys)
    assert code == 0, err
    assert json.loads(out)["wall_energy_j"] == 0.0
    code, out, err = in_process(args, capsys)
    row = next(line for line in out.splitlines() if line.startswith("energy from the wall"))
    assert code == 0 and "0.0000 kWh" in row and "nothing to recharge" in row, row


def test_a_run_that_draws_on_the_cells_recharges_them_through_the_charger() -> None:
    """From full on UDDS the cells give net: E_wall = E_cells/(η_charger·η_battery), 0.86 and 0.98489
    (FASTSim's ``chg_eff`` and √0.97, volt2016's file)."""
    s = hevsim.simulate("volt2016", "udds", trace=False).summary
    cells_j = s.energy_balance_j["battery_chemical_j"]
    assert cells_j > 0.0
    assert s.wall_energy_j == pytest.approx(cells_j / (0.86 * 0.9848857802), rel=1e-12)


def test_the_electric_range_counts_each_cycle_once() -> None:
    """volt2016's constant-efficiency pack drops the same SOC each NYCC (0.01283), so the engine
    first runs in the cycle that takes it below soc_high 0.20 from 0.90: after ⌊0.70/ΔSOC⌋ = 54
    cycles on electricity, and the range lies within the 55th. The test had stopped at 40 cycles,
    the engine never started, and counted the 40th again: 77.84 km, UF 0.679."""
    one = hevsim.simulate("volt2016", "nycc", trace=False).summary
    cycles = math.floor((one.soc_start - 0.20) / (one.soc_start - one.soc_end))
    t = plugin_test("volt2016", "nycc")
    assert t.electric_range_reached and t.depleting_cycles == cycles == 54
    assert cycles * one.distance_m < t.electric_range_m < (cycles + 1) * one.distance_m
    assert t.utility_factor == pytest.approx(fleet_utility_factor(t.electric_range_m), rel=1e-12)


def test_a_range_not_reached_within_the_cap_is_no_figure(monkeypatch) -> None:
    """Stopped before the engine has run, the test reports no range, utility factor or weighted
    figure (NaN, flagged), but the charge-depleting cycles' consumption, the same as the whole test's."""
    whole = plugin_test("volt2016", "nycc")
    monkeypatch.setattr(plugin, "MAX_DEPLETING_CYCLES", 5)
    t = plugin_test("volt2016", "nycc")
    assert not t.electric_range_reached and t.depleting_cycles == 5
    assert all(math.isnan(x) for x in (t.electric_range_m, t.utility_factor, t.weighted_fuel_l_per_100km,
                                       t.weighted_wall_kwh_per_100km))
    assert t.cd_wall_kwh_per_100km == pytest.approx(whole.cd_wall_kwh_per_100km, rel=1e-9)


def test_a_cycle_that_does_not_deplete_the_battery_reaches_no_range() -> None:
    """Down a 6 % grade from full the pack cannot discharge: its SOC stays at 0.90, the engine
    never starts, and one cycle shows it."""
    t_s = np.arange(0.0, 301.0)
    downhill = hevsim.DriveCycle("downhill", t_s, np.minimum(t_s / 10.0, 1.0) * 15.0, grade=np.full(t_s.shape, -0.06))
    t = plugin_test("volt2016", downhill)
    assert not t.electric_range_reached and math.isnan(t.electric_range_m) and t.depleting_cycles == 1
