"""SAE J2841's fleet utility factor (hevsim.plugin), against its closed form at its own points; the
plug-in test refused for a car not charged from the grid; and a plug-in run's energy from the wall."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import hevsim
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
