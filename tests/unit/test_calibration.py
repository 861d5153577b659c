"""hevsim.calibration: a joint fit recovers parameters the model itself made its targets from,
and its uncertainty follows the targets'."""

from __future__ import annotations

import numpy as np
import pytest

import hevsim
from hevsim import calibration, procedures
from hevsim.errors import InputError

CRR = "chassis.rolling_resistance_coefficient"


def synthetic(values: dict[str, float], uncertainty: float) -> list[calibration.Target]:
    """The insight2000's SOC-corrected highway and city figures with ``values`` set, as targets."""
    car = calibration.varied(hevsim.load_vehicle("insight2000"), tuple(values), list(values.values()))
    return [calibration.Target(test, run(car, trace=False).mpg_us_soc_corrected, uncertainty)
            for test, run in procedures.TESTS.items()]


def fitted(truth: dict[str, float], bounds: dict[str, tuple[float, float]]) -> calibration.Fit:
    """A joint fit, from the shipped values, to targets made at ``truth`` (σ 0.5 mpg each); the
    truth lies within two of the fit's standard errors. The model's figures step by up to 0.5 %
    as discrete events (an engine start, a charge-balancing repetition) shift, so a fit to
    noise-free targets still lands off the truth, by about what its uncertainty says."""
    fit = calibration.calibrate("insight2000", bounds, synthetic(truth, 0.5))
    for name, value in truth.items():
        assert abs(fit.value(name) - value) <= 2.0 * fit.standard_error(name), name
    assert fit.chi_squared < 0.05
    return fit


def correlation(fit: calibration.Fit) -> float:
    """ρ of the fit's two parameters, from its covariance."""
    deviation = np.sqrt(np.diag(fit.covariance))
    return fit.covariance[0, 1] / (deviation[0] * deviation[1])


@pytest.fixture(scope="module")
def crr_and_mass() -> calibration.Fit:
    return fitted({CRR: 0.007, "chassis.mass_kg": 1050.0}, {CRR: (0.003, 0.015), "chassis.mass_kg": (900.0, 1200.0)})


def test_joint_fit_recovers_rolling_resistance_and_accessory_load(crr_and_mass):
    """The two tests tell these two apart better than they tell rolling resistance from mass: the
    accessories draw by the hour, the city test's longer, slower share of it."""
    fit = fitted({CRR: 0.007, "accessory.electrical_load_w": 300.0},
                 {CRR: (0.003, 0.015), "accessory.electrical_load_w": (0.0, 1000.0)})
    assert abs(correlation(fit)) < abs(correlation(crr_and_mass))


def test_joint_fit_of_rolling_resistance_and_mass_says_they_are_nearly_one(crr_and_mass):
    """On the highway and city tests the two trade off almost exactly: the fit's covariance says so."""
    assert correlation(crr_and_mass) < -0.9


def test_uncertainty_shrinks_with_the_targets():
    """Standard errors scale with the measurement's: (JᵀWJ)⁻¹ with W = 1/σ²."""
    wide = calibration.calibrate("insight2000", [CRR], [("hwfet_epa", 89.7, 1.0)])
    narrow = calibration.calibrate("insight2000", [CRR], [("hwfet_epa", 89.7, 0.1)])
    assert narrow.value(CRR) == pytest.approx(wide.value(CRR), rel=0.01)
    assert narrow.standard_error(CRR) == pytest.approx(wide.standard_error(CRR) / 10, rel=0.1)
    assert narrow.covariance.shape == (1, 1)
    assert narrow.covariance[0, 0] == pytest.approx(narrow.standard_error(CRR) ** 2)


def test_rolling_resistance_on_the_highway_test():
    """Matched within the target's own uncertainty (its label's rounding): the model's figure
    steps by up to 0.5 % as a shift or a start moves, so no fit lands closer than that."""
    fit = calibration.calibrate_rolling_resistance("insight2000")
    assert fit.predicted[0] == pytest.approx(calibration.EPA_HWFET_RAW_MPG, abs=calibration.EPA_HWFET_ROUNDING_MPG)
    assert 0.0054 < fit.value(CRR) < 0.009


@pytest.mark.parametrize(("parameters", "targets", "field"), [
    (["chassis.no_such_key"], [("hwfet_epa", 89.7, 0.5)], "chassis.no_such_key"),
    ([], [("hwfet_epa", 89.7, 0.5)], "parameters"),
    ([CRR], [], "targets"),
    ([CRR], [("hwfet_epa", 89.7, 0.0)], "targets"),
    ([CRR], [("hwfet_epa", 89.7, 0.5, "speed")], "targets.quantity"),
    # each of these had raised from SciPy or NumPy, or been taken (σ = True as 1)
    ([CRR], [("hwfet_epa", "89.7", 0.37)], "targets"),
    ([CRR], [("hwfet_epa", 89.7, True)], "targets"),
    ([CRR], [(89.7, 89.7, 0.37)], "targets.test"),
    ({CRR: (0.0054, 0.0054)}, [("hwfet_epa", 89.7, 0.37)], CRR),
    ({CRR: 0.01}, [("hwfet_epa", 89.7, 0.37)], CRR),
    ({CRR: (0.001, 0.01, 0.02)}, [("hwfet_epa", 89.7, 0.37)], CRR),
    ({CRR: ("a", "b")}, [("hwfet_epa", 89.7, 0.37)], CRR),
    # beyond the schema's (0, 0.05]: had failed in the fit, naming a value the user never gave
    ({CRR: (-0.01, 0.2)}, [("hwfet_epa", 89.7, 0.37)], CRR),
    # no paths to look up: had raised TypeError ('int' object is not iterable, unhashable type: 'list')
    (5, [("hwfet_epa", 89.7, 0.37)], "parameters"),
    ([[CRR]], [("hwfet_epa", 89.7, 0.37)], "parameters"),
])
def test_bad_input_is_one_line(parameters, targets, field):
    with pytest.raises(InputError) as error:
        calibration.calibrate("insight2000", parameters, targets)
    assert error.value.field == field and "\n" not in str(error.value)


def test_a_count_is_not_fitted():
    """A planet's teeth are a whole number: a fit had stepped them to 30.3 and failed midway."""
    with pytest.raises(InputError, match="planetary.sun_teeth: expected a value that varies continuously"):
        calibration.calibrate("prius_jpn", ["planetary.sun_teeth"], [("hwfet_epa", 50.0, 0.5)])
    with pytest.raises(InputError, match="diff_step"):
        calibration.calibrate("insight2000", [CRR], [("hwfet_epa", 89.7, 0.37)], diff_step="x")


def test_a_fit_held_at_a_bound_says_so():
    """A highway test of 30 mpg is beyond any rolling resistance the schema allows: the fit ends at
    0.05 and had been returned as an estimate with a standard error of 0.0006."""
    with pytest.warns(calibration.BoundReachedWarning, match="ended at a bound"):
        fit = calibration.calibrate("insight2000", [CRR], [("hwfet_epa", 30.0, 0.37)])
    assert fit.at_bound == (CRR,) and np.isnan(fit.standard_error(CRR))
    assert fit.value(CRR) == pytest.approx(0.05)


def test_a_figure_the_car_does_not_have_is_refused():
    """A BEV burns no fuel: its mpg is infinite, and nothing can be fitted to it."""
    with pytest.raises(InputError, match=r"targets\.quantity: expected a figure leaf2016 has a finite value") as error:
        calibration.calibrate("leaf2016", ["chassis.mass_kg"], [("udds", 120.0, 1.0)])
    assert "\n" not in str(error.value)


def test_a_parameter_that_starts_at_zero_is_fitted():
    """The thesis car draws no accessory power: a fit of it had stepped 1 % of nothing, found no slope
    and warned that 60 mpg on the highway was beyond the bounds' reach, ending where it began."""
    fit = calibration.calibrate("thesis", {"accessory.electrical_load_w": (0.0, 2000.0)}, [("hwfet_epa", 60.0, 0.5)])
    assert fit.at_bound == () and 100.0 < fit.value("accessory.electrical_load_w") < 2000.0
    assert fit.predicted[0] == pytest.approx(60.0, abs=0.5)


@pytest.mark.parametrize(("parameters", "field", "fragment"), [
    # the schema's range runs to 1500 rad/s, the fuel map to 628: the fit had failed on its first step,
    # the error naming simulate_batch and 634.6 rad/s, a speed nobody gave
    ({"engine.max_speed_rad_s": (500.0, 1500.0)}, "engine.max_speed_rad_s", "at most the fuel map's last speed"),
    (["engine.max_speed_rad_s"], "engine.max_speed_rad_s", "to exceed launch_speed_rad_s"),
    ({"control.soc_low": (0.1, 0.9)}, "control.soc_low", "soc_high to exceed soc_low"),
])
def test_bounds_that_reach_a_vehicle_its_rules_refuse_are_refused_before_the_fit(parameters, field, fragment):
    with pytest.raises(InputError) as error:
        calibration.calibrate("insight2000", parameters, [("hwfet_epa", 89.7, 0.37)])
    assert error.value.source == "calibrate" and field in error.value.field, str(error.value)
    assert fragment in str(error.value) and "\n" not in str(error.value)


def test_a_test_is_named_in_any_case_and_an_unknown_one_before_the_fit_runs():
    """"FTP75" had been refused as no cycle, the error listing the cycles and not the tests; a name of
    neither was found only once the targets before it had run."""
    fit = calibration.calibrate("insight2000", [CRR], [("HWFET_EPA", 89.7, 0.37)])
    assert fit.predicted[0] == pytest.approx(calibration.EPA_HWFET_RAW_MPG, abs=calibration.EPA_HWFET_ROUNDING_MPG)
    with pytest.raises(InputError) as error:
        calibration.calibrate("insight2000", [CRR], [("hwfet_epa", 89.7, 0.37), ("ftp", 67.8, 0.32)])
    assert error.value.field == "targets.test" and "ftp75, hwfet_epa" in str(error.value)
