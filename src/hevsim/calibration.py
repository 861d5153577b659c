"""Fitting a vehicle's parameters to measured test results, with the fit's uncertainty.

A user with a car's measured results (its EPA tests, a dynamometer run of any cycle) can fit
any of its schema values, named by the dotted paths ``simulate_batch`` overrides use
(``chassis.rolling_resistance_coefficient``, ``chassis.mass_kg``, ``accessory.electrical_load_w``),
jointly: weighted, bounded least squares (``scipy.optimize.least_squares``), each residual
divided by its measurement's standard uncertainty. The fit reports the parameters' covariance
(JᵀWJ)⁻¹, J the Jacobian of the model's figures in the parameters at the solution and
W = diag(1/σ²).

No shipped vehicle is fitted to a result it is validated against: ``hevsim study`` uses this to
show which value of each uncertain parameter would match the Insight's EPA highway test, and
what the city test would then read.
"""

from __future__ import annotations

import itertools
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import least_squares

from . import batch
from .cycles import load_cycle
from .errors import InputError
from .procedures import TESTS, Test, single_cycle
from .simulate import as_vehicle, is_number
from .vehicles import Vehicle

SOURCE = "calibrate"
EPA_HWFET_RAW_MPG = 89.7   # EPA label, 2000 Insight 5-speed: 70 mpg highway / 0.78
EPA_FTP_RAW_MPG = 67.8     # ... and 61 mpg city / 0.90
# A label is rounded to a whole mpg: ±0.5 mpg, uniform, is a standard uncertainty of 0.5/√3 on
# the label, divided by the label factor on the raw figure (the measurement's own repeatability
# is not published for this car and is not included).
EPA_HWFET_ROUNDING_MPG = 0.5 / np.sqrt(3.0) / 0.78
EPA_FTP_ROUNDING_MPG = 0.5 / np.sqrt(3.0) / 0.90
ROLLING_RESISTANCE_ESTIMATE = 0.0054  # ADVISOR WH_INSIGHT: small-car 0.009 less 40 % (the shipped value)
QUANTITIES = ("mpg_us_soc_corrected", "mpg_us", "fuel_l_per_100km_soc_corrected", "fuel_l_per_100km",
              "fuel_l_soc_corrected", "fuel_l")
# Relative finite-difference step of the Jacobian. The model's figures step, by up to about
# 0.5 % of the mpg, as discrete events (an engine start, a repetition of the charge balancing)
# shift; 1 % recovered synthetic parameters best (tests/unit/test_calibration.py).
DIFF_STEP = 0.01
# How near an open end of a schema range (``gt``, ``lt``) the default bounds go, as a share of
# the end (or of 1): a fit may not reach a value the schema refuses (5e-324 above 0 is one).
OPEN_END_MARGIN = 1e-9


class BoundReachedWarning(UserWarning):
    """A fitted value ended at one of its bounds: there it is no estimate, and has no standard error."""


@dataclass(frozen=True)
class Target:
    """A measured result: ``quantity`` (a figure of ``procedures.Test``) of ``test`` (an EPA test
    of ``procedures.TESTS`` or a drive cycle, run by ``single_cycle``), its ``value`` and its
    standard ``uncertainty``, both in that figure's unit."""

    test: str
    value: float
    uncertainty: float
    quantity: str = "mpg_us_soc_corrected"


@dataclass(frozen=True)
class Fit:
    """Fitted ``values`` of ``parameters`` (schema units), their covariance and standard errors,
    the model's figure for each target at the fit, and χ² = Σ((model − measured)/σ)². A value
    held at a bound (``at_bound``) has a NaN standard error: the fit did not find it, the bound did."""

    parameters: tuple[str, ...]
    values: np.ndarray
    covariance: np.ndarray
    standard_errors: np.ndarray
    targets: tuple[Target, ...]
    predicted: np.ndarray
    chi_squared: float
    evaluations: int
    vehicle: Vehicle
    at_bound: tuple[str, ...] = ()

    def value(self, parameter: str) -> float:
        return float(self.values[self.parameters.index(parameter)])

    def standard_error(self, parameter: str) -> float:
        return float(self.standard_errors[self.parameters.index(parameter)])


def calibrate(vehicle: Vehicle | str, parameters: Sequence[str] | Mapping[str, tuple[float, float]],
              targets: Sequence[Target | tuple], dt: float | None = None, *,
              diff_step: float = DIFF_STEP) -> Fit:
    """Fit ``parameters`` of ``vehicle`` jointly to ``targets`` (``Target``s or tuples of its
    fields), from the vehicle's own values. ``parameters``: schema paths, or a mapping of each to
    its (low, high) bounds (default: the schema's range). Minimises Σ((model − measured)/σ)²
    by least squares (trust-region reflective, bounded) on the parameters relative to their
    starting values (``fit_coordinates``), so that a mass and a coefficient weigh alike."""
    vehicle = as_vehicle(vehicle)
    targets = checked_targets(targets)
    bounds = checked_bounds(vehicle, parameters)
    check_corners(vehicle, bounds)
    if not (is_number(diff_step) and 0.0 < diff_step < 1.0):
        raise InputError(SOURCE, "diff_step", "a relative step between 0 and 1", diff_step)
    names = tuple(bounds)
    start = np.array([batch.own_value(vehicle, name) for name in names], dtype=float)
    origin, scale = fit_coordinates(start, bounds)
    low, high = ((np.array([bounds[n][i] for n in names]) - origin) / scale for i in (0, 1))
    measured = np.array([t.value for t in targets])
    sigma = np.array([t.uncertainty for t in targets])

    def residuals(relative: np.ndarray) -> np.ndarray:
        model = figures(varied(vehicle, names, origin + relative * scale), targets, dt)
        check_finite_figures(vehicle, targets, model)
        return (model - measured) / sigma

    solution = least_squares(residuals, np.clip((start - origin) / scale, low, high), bounds=(low, high),
                             diff_step=diff_step, x_scale=1.0, xtol=1e-8, ftol=1e-10)
    covariance = covariance_of(solution.jac) * np.outer(scale, scale)
    values = origin + solution.x * scale
    fitted = varied(vehicle, names, values)
    at_bound = tuple(name for name, active in zip(names, solution.active_mask, strict=True) if active != 0)
    errors = np.where(solution.active_mask != 0, np.nan, np.sqrt(np.diag(covariance)))
    predicted = figures(fitted, targets, dt)
    if at_bound:
        held = ", ".join(f"{name} at {values[names.index(name)]:g}" for name in at_bound)
        read = ", ".join(f"{t.test} {m:g} against {t.value:g}" for t, m in zip(targets, predicted, strict=True))
        warnings.warn(BoundReachedWarning(f"{vehicle.name}: the fit ended at a bound ({held}), where the targets "
                                          f"read {read}: no estimate there; the targets are beyond the bounds' "
                                          "reach, or the bounds too narrow"), stacklevel=2)
    return Fit(names, values, covariance, errors, targets, predicted, float(2.0 * solution.cost), int(solution.nfev),
               fitted, at_bound)


def fit_coordinates(start: np.ndarray, bounds: dict[str, tuple[float, float]]) -> tuple[np.ndarray, np.ndarray]:
    """(origin, scale) of the coordinates x the fit moves, value = origin + x·scale: relative to the
    starting value (origin 0, scale |start|), so that a mass and a coefficient weigh alike. SciPy's
    steps are shares of x, so a start of zero is put at x = 1, a unit of x the width of the bounds
    (1 where they have none): from x = 0 the fit of an accessory load of 0 W had stepped by
    nothing, found no slope and ended where it began."""
    width = np.array([high - low for low, high in bounds.values()])
    scale = np.where(start != 0.0, np.abs(start), np.where(np.isfinite(width), width, 1.0))
    return np.where(start != 0.0, 0.0, -scale), scale


def covariance_of(jacobian: np.ndarray) -> np.ndarray:
    """(JᵀWJ)⁻¹ from the Jacobian of the weighted residuals (which is W^½·J); infinite where the
    targets do not determine the parameters (a singular JᵀWJ)."""
    information = jacobian.T @ jacobian
    try:
        return np.linalg.inv(information)
    except np.linalg.LinAlgError:
        return np.full_like(information, np.inf)


def varied(vehicle: Vehicle, names: tuple[str, ...], values: np.ndarray) -> Vehicle:
    """The vehicle with the schema values at ``names`` set to ``values``."""
    return batch.variant(vehicle, {name: float(v) for name, v in zip(names, values, strict=True)}, 0)


def figures(vehicle: Vehicle, targets: tuple[Target, ...], dt: float | None) -> np.ndarray:
    """The model's figure for each target; each test run once however many targets it has."""
    runs: dict[str, Test] = {}
    for target in targets:
        if target.test not in runs:
            run = TESTS.get(target.test)
            runs[target.test] = (run(vehicle, dt, trace=False) if run is not None
                                 else single_cycle(vehicle, target.test, dt, trace=False))
    return np.array([getattr(runs[t.test], t.quantity) for t in targets], dtype=float)


def checked_targets(targets: Sequence[Target | tuple]) -> tuple[Target, ...]:
    """``targets`` as ``Target``s: at least one, each a known figure with a finite value and a
    positive uncertainty; ``InputError`` otherwise."""
    if isinstance(targets, Target | str) or not isinstance(targets, Sequence) or not targets:
        raise InputError(SOURCE, "targets", "a non-empty list of (test, measured value, standard uncertainty)",
                         targets)
    checked = []
    for given in targets:
        try:
            target = given if isinstance(given, Target) else Target(*given)
        except TypeError:
            raise InputError(SOURCE, "targets", "(test, measured value, standard uncertainty[, quantity])",
                             given) from None
        if not isinstance(target.test, str):
            raise InputError(SOURCE, "targets.test", "a test procedure or drive cycle, by name", target.test)
        target = with_known_test(target)
        if target.quantity not in QUANTITIES:
            raise InputError(SOURCE, "targets.quantity", f"one of {', '.join(QUANTITIES)}", target.quantity)
        if not (is_number(target.value) and is_number(target.uncertainty) and np.isfinite(target.value)
                and np.isfinite(target.uncertainty) and target.uncertainty > 0.0):
            raise InputError(SOURCE, "targets", "a finite measured value and a positive standard uncertainty", given)
        checked.append(target)
    return tuple(checked)


def with_known_test(target: Target) -> Target:
    """``target`` with its test a test procedure's name as ``TESTS`` spells it (the command line
    takes "FTP75" too), or a cycle ``load_cycle`` reads; ``InputError`` otherwise, before any run
    (an unknown name had been found only once the targets before it had run, and told as no cycle,
    the tests left out of what it could be)."""
    name = target.test.strip().lower()
    if name in TESTS:
        return replace(target, test=name)
    try:
        load_cycle(target.test)
    except InputError as error:
        if error.field != "cycle":  # a cycle file's own error names the file
            raise
        raise InputError(SOURCE, "targets.test", f"a test procedure ({', '.join(TESTS)}) or a drive cycle, "
                         f"{error.expected}", target.test) from None
    return target


def check_finite_figures(vehicle: Vehicle, targets: tuple[Target, ...], figures_now: np.ndarray) -> None:
    """``InputError`` for a target the vehicle gives no finite figure for (the mpg of a car
    that burns no fuel on the test): nothing could be fitted to it. Checked on every evaluation,
    the first (at the vehicle's own values) included, so the check costs no run of its own."""
    for target, figure in zip(targets, figures_now, strict=True):
        if not np.isfinite(figure):
            raise InputError(SOURCE, "targets.quantity", f"a figure {vehicle.name} has a finite value for on "
                             f"{target.test} (its {target.quantity} there is {figure:g})", target.quantity)


def checked_bounds(vehicle: Vehicle, parameters) -> dict[str, tuple[float, float]]:
    """Each parameter's (low, high) bounds: given, within the schema's range, or that range
    (``schema_bounds``); ``InputError`` for a path the vehicle cannot vary, a count, or none."""
    given = named_parameters(parameters)
    bounds = {}
    for name, pair in given.items():
        try:
            owner = batch.owner_of(vehicle, name)
        except InputError as error:
            raise InputError(SOURCE, error.field, error.expected) from None
        key = name.rpartition(".")[2]
        if batch.whole_numbers(owner, key):
            raise InputError(SOURCE, name, "a value that varies continuously (this one is a count)")
        widest = schema_bounds(owner, name)
        if pair is None:
            low, high = widest
        elif isinstance(pair, str) or not isinstance(pair, Sequence) or len(pair) != 2 \
                or not all(is_number(end) for end in pair) or not widest[0] <= pair[0] < pair[1] <= widest[1]:
            raise InputError(SOURCE, name, f"(low, high) bounds, low below high, within {batch.allowed(owner, name)}",
                             pair)
        else:
            low, high = map(float, pair)
        own = batch.own_value(vehicle, name)
        if not low <= own <= high:
            raise InputError(SOURCE, name, f"(low, high) bounds around the vehicle's own value {own:g}", pair)
        bounds[name] = (low, high)
    return bounds


def check_corners(vehicle: Vehicle, bounds: dict[str, tuple[float, float]]) -> None:
    """InputError for bounds within which the vehicle's rules refuse a vehicle (an engine governed
    beyond its fuel map, soc_low above soc_high): the fit had failed on its way there, the error
    naming the batch and a value nobody gave. Each rule holds or fails monotonically in each value
    (``batch.rule_rows``), so the bounds' corners tell; an unbounded end is checked at the vehicle's
    own value."""
    ends = [[end if np.isfinite(end) else batch.own_value(vehicle, name) for end in pair]
            for name, pair in bounds.items()]
    for corner in itertools.product(*ends):
        try:
            batch.checked_variants(vehicle, dict(zip(bounds, corner, strict=True)))
        except InputError as error:
            raise InputError(SOURCE, error.field, f"(low, high) bounds within which {vehicle.name} can be built, "
                             f"{error.expected}", error.got) from None


def named_parameters(parameters) -> dict:
    """``{path: (low, high) or None}`` of the paths, or the mapping, given; ``InputError`` for
    anything else (a path alone, a number, a list of lists: no paths to look up)."""
    try:
        given = dict(parameters) if isinstance(parameters, Mapping) else dict.fromkeys(parameters)
    except TypeError:  # not iterable, or its items unhashable
        given = {}
    if isinstance(parameters, str) or not given:
        raise InputError(SOURCE, "parameters", "a non-empty list of schema paths, such as "
                                               "'chassis.rolling_resistance_coefficient'", parameters)
    return given


def schema_bounds(owner, name: str) -> tuple[float, float]:
    """The schema's range of ``name`` as closed bounds for the optimiser (an open end moved in
    by ``OPEN_END_MARGIN``)."""
    rule = batch.limits(owner, name)

    def inside(end: float, towards: float) -> float:
        return end + towards * OPEN_END_MARGIN * max(abs(end), 1.0)

    low = rule.get("ge", inside(rule["gt"], 1.0) if "gt" in rule else -np.inf)
    high = rule.get("le", inside(rule["lt"], -1.0) if "lt" in rule else np.inf)
    return float(low), float(high)


def calibrate_rolling_resistance(vehicle: Vehicle | str, target_mpg: float = EPA_HWFET_RAW_MPG,
                                 dt: float | None = None) -> Fit:
    """The rolling-resistance coefficient at which the SOC-corrected EPA highway test gives
    ``target_mpg`` (σ: the label's rounding)."""
    return calibrate(vehicle, ["chassis.rolling_resistance_coefficient"],
                     [Target("hwfet_epa", target_mpg, EPA_HWFET_ROUNDING_MPG)], dt)
