"""insight2000 against the real 2000 Insight's EPA results, SOC-corrected.

Nothing in the vehicle file is fitted to these results: both tests are predictions.

The uncertainty the tolerances come from:
- the EPA figure's own: the label (61 city / 70 highway) is rounded to a whole mpg, a standard
  uncertainty of 0.5/√3 mpg on the label, 0.32 mpg on the raw city and 0.37 mpg on the raw
  highway figure (``calibration.EPA_*_ROUNDING_MPG``); the test's repeatability on this car is
  not published and is not included;
- the model's: each uncertain knob (``study.KNOBS``: rolling resistance, the axle's drag, mass,
  drag coefficient, accessory load) across its sourced plausible range. The EPA figure must lie within the range
  of predictions those ends give, widened by twice the rounding uncertainty.
- the knob spread: each knob alone set to match the highway test predicts a city figure; the EPA
  city figure must lie within the spread of those predictions, widened likewise.
- the peer: ANL's PSAT Insight within 5 % of measured fuel economy.
"""

from __future__ import annotations

import pandas as pd
import pytest

import hevsim
from hevsim import calibration, procedures, study
from hevsim.study import CEILING_MPG

EPA = {"ftp75": (calibration.EPA_FTP_RAW_MPG, calibration.EPA_FTP_ROUNDING_MPG),
       "hwfet_epa": (calibration.EPA_HWFET_RAW_MPG, calibration.EPA_HWFET_ROUNDING_MPG)}


@pytest.fixture(scope="module")
def validation() -> tuple[pd.DataFrame, pd.DataFrame]:
    rows, knobs, _ = study.validate(None)
    return pd.DataFrame(rows).set_index("test"), pd.DataFrame(knobs)


def test_shipped_road_load_is_the_cited_estimate():
    """ADVISOR WH_INSIGHT's rolling resistance 0.0054 and axle loss 1.6 N·m + 0.004 N·m/kg, not
    values fitted to the EPA tests."""
    chassis = hevsim.load_vehicle("insight2000").spec.chassis
    assert chassis.rolling_resistance_coefficient == calibration.ROLLING_RESISTANCE_ESTIMATE == 0.0054
    assert (chassis.axle_loss_torque_nm, chassis.axle_loss_torque_per_kg_nm) == (1.6, 0.004)


@pytest.mark.parametrize("test", ["ftp75", "hwfet_epa"])
def test_epa_figure_within_the_predictions_across_the_knobs(validation, test):
    _, knobs = validation
    epa, sigma = EPA[test]
    column = "ftp75" if test == "ftp75" else "hwfet"
    ends = knobs[[f"{column}_at_low", f"{column}_at_high"]].to_numpy()
    assert ends.min() - 2 * sigma <= epa <= ends.max() + 2 * sigma


@pytest.mark.xfail(strict=True, reason="with the highway test matched by any one knob the city reads 68.6 to 69.7 "
                                       "mpg (+1.1 to +2.8 %): the EPA's 67.8 lies 0.13 mpg below that spread less "
                                       "twice the label's rounding; the car reads +3.2 % city and +1.0 % highway")
def test_epa_city_within_the_knob_spread(validation):
    _, knobs = validation
    epa, sigma = EPA["ftp75"]
    low, high = study.knob_spread(knobs)
    assert low - 2 * sigma <= epa <= high + 2 * sigma


def test_hwfet_predicted_within_5_percent_of_epa(validation):
    rows, _ = validation
    assert rows.loc["hwfet_epa", "mpg_us_soc_corrected"] == pytest.approx(calibration.EPA_HWFET_RAW_MPG, rel=0.05)


def test_ftp75_predicted_within_5_percent_of_epa(validation):
    rows, _ = validation
    assert rows.loc["ftp75", "mpg_us_soc_corrected"] == pytest.approx(calibration.EPA_FTP_RAW_MPG, rel=0.05)


@pytest.mark.parametrize("vehicle", ["thesis", "insight2000"])
@pytest.mark.parametrize("cycle", sorted(CEILING_MPG))
def test_corrected_economy_respects_the_physical_ceiling(vehicle, cycle):
    test = procedures.single_cycle(vehicle, cycle, trace=False)
    assert test.mpg_us_soc_corrected <= CEILING_MPG[cycle]
    assert test.mpg_us <= CEILING_MPG[cycle]
