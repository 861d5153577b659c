"""fusion2012 and leaf2016 against their EPA labels, and fusion2012 against FASTSim 3.1.0.

The label is not what the lab measured: 40 CFR 600.210-08 derives it from the unadjusted FTP and
HWFET results as

    city = 1/(0.003259 + 1.1805/FTP),   highway = 1/(0.001376 + 1.3466/HWFET)   (mpg),

so the lab figures hevsim's FTP-75 and HWFET tests (``hevsim.procedures``: the FTP's first bag
from a cold engine, with the warm-up model FASTSim calibrated for this car) compare with are those
equations solved for FTP and HWFET. A BEV's label consumption is its unadjusted consumption / 0.7, measured as AC energy
from the wall: hevsim's ``wall_wh_per_mile`` is compared with 0.7 × the label's.

Labels (their sources: src/hevsim/vehicles/data/SOURCES.md): the 2012 Ford Fusion 2.5 L automatic
23 city / 33 highway mpg; the 2016 Nissan Leaf 30 kWh 124 city / 101 highway MPGe at 33.705 kWh per
gallon equivalent. Tolerance 8 %
each. Both vehicles run at dt = 1 s; the Leaf on the shipped cycles "udds" and "hwfet" (EPA's BEV
test, SAE J1634, is not modelled).
"""

from __future__ import annotations

import functools

import pytest

import hevsim
from hevsim import procedures

DT_S = 1.0
TOLERANCE = 0.08

# 40 CFR 600.210-08: label = 1/(intercept + slope/unadjusted), mpg.
CITY_INTERCEPT, CITY_SLOPE = 0.003259, 1.1805
HIGHWAY_INTERCEPT, HIGHWAY_SLOPE = 0.001376, 1.3466
BEV_LABEL_FACTOR = 0.7         # EPA: BEV label consumption = unadjusted consumption / 0.7
WH_PER_GALLON_EQUIVALENT = 33_705.0

FUSION_LABEL_MPG = {"ftp75": 23.0, "hwfet_epa": 33.0}  # fusion2012_epa_label_web
LEAF_LABEL_MPGE = {"udds": 124.0, "hwfet": 101.0}     # leaf2016_epa_web
EQUATION = {"ftp75": (CITY_INTERCEPT, CITY_SLOPE), "hwfet_epa": (HIGHWAY_INTERCEPT, HIGHWAY_SLOPE)}

# FASTSim 3.1.0 on its own record of the same car, over UDDS. Measured by running
# fastsim.SimDrive(fastsim.Vehicle.from_resource("2012_Ford_Fusion.yaml"),
#                  fastsim.Cycle.from_resource("udds.csv")).walk()
# with fastsim 3.1.0 and reading veh.pt_type.Conv.fc.state.energy_fuel_joules (26.29 MJ, the
# fuel at its LHV) and the distance driven (11.99 km).
FASTSIM_FUSION_UDDS_FUEL_J = 26.29e6
FASTSIM_UDDS_DISTANCE_M = 11.99e3
PEER_TOLERANCE = 0.02


@functools.cache
def summary(vehicle: str, cycle: str) -> hevsim.Summary:
    return hevsim.simulate(vehicle, cycle, DT_S, trace=False).summary


def unadjusted_mpg(label_mpg: float, test: str) -> float:
    """The lab figure behind a label figure: 40 CFR 600.210-08's equation solved for it."""
    intercept, slope = EQUATION[test]
    return slope / (1.0 / label_mpg - intercept)


def unadjusted_wh_per_mile(label_mpge: float) -> float:
    """A BEV's unadjusted AC consumption behind its label MPGe."""
    return BEV_LABEL_FACTOR * WH_PER_GALLON_EQUIVALENT / label_mpge


FUSION_CITY_MISS = (
    "hevsim's FTP-75 gives ~31.9 mpg against the ≈29.35 mpg behind the label (+8.8 %; +7.1 to +10.4 % across the "
    "warm-up model's uncertain values, README): the record's level-0 parameterisation has no torque converter and "
    "an engine efficiency blind to engine speed; warm, on UDDS, FASTSim 3.1.0 itself gives 34.4 mpg")


@pytest.mark.parametrize("test", [
    pytest.param("ftp75", marks=pytest.mark.xfail(strict=True, reason=FUSION_CITY_MISS), id="ftp75-city"),
    pytest.param("hwfet_epa", id="hwfet-highway"),
])
def test_fusion2012_fuel_economy_matches_its_label(test: str) -> None:
    result = procedures.TESTS[test]("fusion2012", DT_S, trace=False)
    assert all(run.summary.trace_followed for run in result.raw)
    assert result.mpg_us == pytest.approx(unadjusted_mpg(FUSION_LABEL_MPG[test], test), rel=TOLERANCE)


@pytest.mark.parametrize("cycle", [pytest.param("udds", id="udds-city"), pytest.param("hwfet", id="hwfet-highway")])
def test_leaf2016_wall_energy_matches_its_label(cycle: str) -> None:
    s = summary("leaf2016", cycle)
    assert s.trace_followed and s.fuel_g == 0.0
    assert s.wall_wh_per_mile == pytest.approx(unadjusted_wh_per_mile(LEAF_LABEL_MPGE[cycle]), rel=TOLERANCE)


@pytest.mark.parametrize("cycle", ["udds", "hwfet"])
def test_leaf2016_wall_energy_is_the_cells_energy_through_charger_and_battery(cycle: str) -> None:
    """What the label is compared with: the AC energy that restores the cells' energy drawn,
    E_cells / (η_charger · η_battery one way), with the efficiencies of leaf2016.json."""
    spec = hevsim.load_vehicle("leaf2016").spec
    s = summary("leaf2016", cycle)
    cells_j = s.energy_balance_j["battery_chemical_j"]
    assert cells_j > 0.0
    assert s.wall_energy_j == pytest.approx(cells_j / (spec.charger.efficiency * spec.battery.efficiency_one_way),
                                            rel=1e-12)


def test_fusion2012_udds_fuel_energy_matches_fastsim() -> None:
    """The same record over the same cycle: fuel energy within 2 % of FASTSim 3.1.0's."""
    s = summary("fusion2012", "udds")
    assert s.distance_m == pytest.approx(FASTSIM_UDDS_DISTANCE_M, abs=5.0)  # 11.99 km, to its last digit
    assert s.fuel_energy_j == pytest.approx(FASTSIM_FUSION_UDDS_FUEL_J, rel=PEER_TOLERANCE)
