"""hevsim.calibration: a joint fit recovers parameters the model itself made its targets from,
and its uncertainty follows the targets'."""

from __future__ import annotations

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


def test_joint_fit_recovers_rolling_resistance_and_accessory_load():
    truth = {CRR: 0.007, "accessory.electrical_load_w": 300.0}
    fit = calibration.calibrate("insight2000", {CRR: (0.003, 0.015), "accessory.electrical_load_w": (0.0, 1000.0)},
                                synthetic(truth, 0.5))
    for name, value in truth.items():
        assert fit.value(name) == pytest.approx(value, rel=0.01)
    assert fit.chi_squared < 0.01


@pytest.mark.xfail(strict=True, reason="stops at Crr 0.00746 (+6.6 %), 1018 kg (-3.0 %): on these two tests the "
                                       "two are nearly degenerate (correlation -0.97), and the model's figures step "
                                       "by up to 0.5 % as discrete events shift, so the fit halts on a step")
def test_joint_fit_recovers_rolling_resistance_and_mass():
    truth = {CRR: 0.007, "chassis.mass_kg": 1050.0}
    fit = calibration.calibrate("insight2000", {CRR: (0.003, 0.015), "chassis.mass_kg": (900.0, 1200.0)},
                                synthetic(truth, 0.5))
    for name, value in truth.items():
        assert fit.value(name) == pytest.approx(value, rel=0.01)


def test_uncertainty_shrinks_with_the_targets():
    """Standard errors scale with the measurement's: (JᵀWJ)⁻¹ with W = 1/σ²."""
    wide = calibration.calibrate("insight2000", [CRR], [("hwfet_epa", 89.7, 1.0)])
    narrow = calibration.calibrate("insight2000", [CRR], [("hwfet_epa", 89.7, 0.1)])
    assert narrow.value(CRR) == pytest.approx(wide.value(CRR), rel=0.01)
    assert narrow.standard_error(CRR) == pytest.approx(wide.standard_error(CRR) / 10, rel=0.1)
    assert narrow.covariance.shape == (1, 1)
    assert narrow.covariance[0, 0] == pytest.approx(narrow.standard_error(CRR) ** 2)


def test_rolling_resistance_on_the_highway_test():
    fit = calibration.calibrate_rolling_resistance("insight2000")
    assert fit.predicted[0] == pytest.approx(calibration.EPA_HWFET_RAW_MPG, abs=0.05)
    assert 0.0054 < fit.value(CRR) < 0.009


@pytest.mark.parametrize(("parameters", "targets", "field"), [
    (["chassis.no_such_key"], [("hwfet_epa", 89.7, 0.5)], "chassis.no_such_key"),
    ([], [("hwfet_epa", 89.7, 0.5)], "parameters"),
    ([CRR], [], "targets"),
    ([CRR], [("hwfet_epa", 89.7, 0.0)], "targets"),
    ([CRR], [("hwfet_epa", 89.7, 0.5, "speed")], "targets.quantity"),
])
def test_bad_input_is_one_line(parameters, targets, field):
    with pytest.raises(InputError) as error:
        calibration.calibrate("insight2000", parameters, targets)
    assert error.value.field == field and "\n" not in str(error.value)
