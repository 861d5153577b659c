"""volt2016, a plug-in series hybrid on NREL FASTSim's record of the 2016 Chevrolet Volt, against
its EPA label: 53 mi of electric range and 42 mpg charge-sustaining combined (the record's
``val_cd_range_mi`` and ``val_comb_mpgge``, FASTSim's vehicle database row 13), 106 MPGe
charge-depleting combined, and 43 city / 42 highway mpg charge-sustaining, which the record leaves
blank (EPA's label; src/hevsim/vehicles/data/SOURCES.md, *the plug-in series hybrid*).

The label is not what the lab measured. Its electric range and its charge-depleting MPGe are 0.7
times the unadjusted ones (EPA's factor for electric operation, as for a BEV), MPGe counting AC
energy from the wall at 33.705 kWh per gallon equivalent; its charge-sustaining city and highway
figures are 40 CFR 600.210-08's derived 5-cycle equations of the unadjusted FTP and HWFET results,

    city = 1/(0.003259 + 1.1805/FTP),   highway = 1/(0.001376 + 1.3466/HWFET)   (mpg),

and combined figures weight city and highway 55/45 (harmonically for mpg and MPGe, that is
linearly in consumption). hevsim's UDDS stands in for the FTP (no cold start is modelled for this
car). Tolerance 10 % each; nothing of the vehicle file was fitted to these figures. The combined
charge-sustaining figure agrees better than either of its halves: the city one is 8.9 % above the
label's, the highway one 6.3 % below it.
"""

from __future__ import annotations

import functools
import re
from pathlib import Path

import pytest

from hevsim.plugin import plugin_test
from hevsim.units import M_PER_MILE

TOLERANCE = 0.10
LABEL_FACTOR = 0.7
WH_PER_GALLON_EQUIVALENT = 33_705.0
CITY_SHARE = 0.55
LABEL_RANGE_MI, LABEL_CD_MPGE = 53.0, 106.0
LABEL_CS_MPG = {"city": 43.0, "highway": 42.0, "combined": 42.0}
README = Path(__file__).resolve().parents[2] / "README.md"


@functools.cache
def plugin_result(cycle: str):
    return plugin_test("volt2016", cycle)


def combined(city: float, highway: float) -> float:
    """55/45 weighting of a consumption (per distance)."""
    return CITY_SHARE * city + (1.0 - CITY_SHARE) * highway


def test_electric_range_matches_the_label() -> None:
    udds, hwfet = plugin_result("udds"), plugin_result("hwfet")
    unadjusted_mi = combined(udds.electric_range_m, hwfet.electric_range_m) / M_PER_MILE
    assert LABEL_FACTOR * unadjusted_mi == pytest.approx(LABEL_RANGE_MI, rel=TOLERANCE)


def test_charge_depleting_mpge_matches_the_label() -> None:
    wh_per_mile = {c: plugin_result(c).cd_wall_kwh_per_100km * 1e3 * M_PER_MILE / 1e5 for c in ("udds", "hwfet")}
    unadjusted_mpge = WH_PER_GALLON_EQUIVALENT / combined(wh_per_mile["udds"], wh_per_mile["hwfet"])
    assert LABEL_FACTOR * unadjusted_mpge == pytest.approx(LABEL_CD_MPGE, rel=TOLERANCE)


def charge_sustaining_label_mpg() -> dict[str, float]:
    """The charge-sustaining label figures of hevsim's unadjusted UDDS and HWFET (40 CFR 600.210-08)."""
    city = 1.0 / (0.003259 + 1.1805 / plugin_result("udds").cs_mpg_us)
    highway = 1.0 / (0.001376 + 1.3466 / plugin_result("hwfet").cs_mpg_us)
    return {"city": city, "highway": highway, "combined": 1.0 / combined(1.0 / city, 1.0 / highway)}


@pytest.mark.parametrize("figure", sorted(LABEL_CS_MPG))
def test_charge_sustaining_fuel_economy_matches_the_label(figure: str) -> None:
    assert charge_sustaining_label_mpg()[figure] == pytest.approx(LABEL_CS_MPG[figure], rel=TOLERANCE)


def test_weighted_figures_split_by_the_utility_factor() -> None:
    """UF of the range: the weighted fuel is (1 − UF) of the charge-sustaining fuel, the weighted
    electricity UF of the charge-depleting; a 50-80 mi range gives UF 0.69-0.82 (SAE J2841 fleet)."""
    t = plugin_result("udds")
    assert 0.69 < t.utility_factor < 0.82
    assert t.weighted_fuel_l_per_100km == pytest.approx((1.0 - t.utility_factor) * t.cs_fuel_l_per_100km, rel=1e-12)
    assert t.weighted_wall_kwh_per_100km == pytest.approx(t.utility_factor * t.cd_wall_kwh_per_100km, rel=1e-12)


def readme_plugin_table() -> dict[str, str]:
    """README's table of the plug-in's figures: each row's second cell (UDDS / HWFET), by its first."""
    text = README.read_text(encoding="utf-8")
    section = text[text.index("### The plug-in: volt2016"):]
    section = section[:section.index("\n### ")]
    cells = (line.strip("|").split("|") for line in section.splitlines() if line.startswith("|"))
    return {row[0].strip(): row[1].strip() for row in cells if len(row) > 1}


@pytest.mark.parametrize("row, udds_hwfet", [
    ("electric range", lambda t: t.electric_range_m / M_PER_MILE),
    ("charge-depleting", lambda t: t.cd_wall_kwh_per_100km),
    ("charge-sustaining", lambda t: t.cs_mpg_us),
    ("utility factor (fleet)", lambda t: t.utility_factor)])
def test_the_readme_table_gives_the_figures_measured_here(row: str, udds_hwfet) -> None:
    """README's plug-in table, UDDS / HWFET, within half a unit of the last digit it prints. Its
    highway charge-sustaining figure had read 55.9 mpg where the test gives 56.03."""
    printed = re.match(r"([\d.]+) / ([\d.]+)", readme_plugin_table()[row]).groups()
    for text, cycle in zip(printed, ("udds", "hwfet"), strict=True):
        half_unit = 0.5 * 10.0 ** -len(text.partition(".")[2])
        assert abs(udds_hwfet(plugin_result(cycle)) - float(text)) <= half_unit * (1.0 + 1e-9), (row, cycle, text)
