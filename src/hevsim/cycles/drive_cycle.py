"""A drive cycle: vehicle speed and road grade as functions of time, in SI units."""

from __future__ import annotations

import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from hevsim.errors import ARGUMENT, InputError, check_unmasked
from hevsim.limits import (LAUNCH_SPEED_MPS, MAX_ACCELERATION_MPS2, MAX_GRADE_ANY, MAX_SPEED_MPS,
                           MIN_PEAK_ACCELERATION_MPS2, check_steps)


def _frozen(name: str, field: str, values: object) -> np.ndarray:
    """A read-only float64 copy, so a cycle can be shared without being changed behind its back.
    Only numbers (not text, not a table: one column each) are accepted."""
    kind = _kind(values)
    if kind not in "iuf":
        got = type(values).__name__ if kind in ("table", "ragged", "O") else f"an array of {np.asarray(values).dtype}"
        raise InputError(name, field, "a 1-D sequence of numbers", got)
    check_unmasked(name, field, values)  # the values under a mask would be driven as data
    if (isinstance(values, np.ndarray) and values.dtype == np.float64 and values.base is None
            and not values.flags.writeable):
        return values  # read-only and its own memory already: a copy would only double a long cycle's
    array = np.array(values, dtype=np.float64, copy=True)
    array.flags.writeable = False
    return array


def _kind(values: object) -> str:
    """NumPy's kind of the array ``values`` make; "table" for a DataFrame, "ragged" for rows of
    unequal length (of which NumPy makes no array)."""
    if hasattr(values, "columns"):
        return "table"
    try:
        return np.asarray(values).dtype.kind
    except ValueError:
        return "ragged"


def _seconds(origin: str, field: str, value: object) -> float:
    """A time in s given as a real number (not text, not True), as a float; InputError otherwise."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | float | np.integer | np.floating):
        raise InputError(origin, field, "a number of seconds", type(value).__name__)
    return float(value)


def moment(t_s: float) -> str:
    """A time, s, as the digits an error names it by: a log's epoch time 1700000001.25, which
    ``:g`` made 1.7e+09, the same for every sample of the log."""
    return f"{t_s:.15g}"


def _read_only(array: np.ndarray) -> np.ndarray:
    """``array``, made read-only: a cycle takes it without a copy (``_frozen``)."""
    array.flags.writeable = False
    return array


INTEGRAL_PIECE = 1 << 16  # samples a piece of a long integral
# A speed below a micrometre a week is no measurement: it is zero (a subnormal one would
# overflow the cycle's distance grid).
NEGLIGIBLE_SPEED_MPS = 1e-12
# Fluctuation is judged against the trace's means over a second: a driver follows the trace with a
# response of about a second (the loop's CATCH_UP_S), and the standard cycles are given at 1 s.
FLUCTUATION_WINDOW_S = 1.0
# A trace whose changes within a second add more than this share and this much to the kinetic
# energy it asks (its PKE, m/s²) is taken for noise: the shipped cycles, sampled at 0.1 to 0.5 s,
# add at most 0.067 and 0.026 m/s² (US06); 0.02 m/s of noise at 10 Hz adds 0.27 and 0.094 m/s² to
# UDDS, 0.2 m/s² to a cruise at 25 m/s (where the share is 13), 0.005 m/s of it 0.05 m/s².
FLUCTUATION_WARNING = 0.15
FLUCTUATION_WARNING_MPS2 = 0.05
# A mean over a window is the difference of two running distances over the window: over less than
# this the difference loses the digits that matter (over 1e-12 s, UDDS lost 467 m).
MIN_SMOOTHING_WINDOW_S = 0.01
# Samples this far apart with the speed changing between them are a log's dropout, not a ramp: the
# shipped cycles' longest between two samples is 22 s (Japan 10-15's breakpoints). A stop or a
# cruise given by its ends is a straight line as meant, however long.
GAP_WARNING_S = 60.0


class FluctuatingCycleWarning(UserWarning):
    """A cycle whose speed changes within each second ask much more kinetic energy than its means
    over a second (``DriveCycle.fluctuation``): a logged speed's noise, which a run at a step
    below a second drives as if the car had."""


class CycleGapWarning(UserWarning):
    """A cycle with samples more than ``GAP_WARNING_S`` apart and a different speed at each:
    a log's dropout, which a run drives as a straight line from the one speed to the other."""


class OffSampleStepWarning(UserWarning):
    """A time step that falls between a cycle's samples: each step is a straight line from one
    point of the trace to the next, across the samples between, and the run drives a gentler
    cycle than the one given."""


@dataclass(frozen=True, eq=False)  # eq=False: element-wise array comparison has no single truth value
class DriveCycle:
    """Speed (m/s) and grade (rise/run) sampled at strictly increasing times (s).

    Between samples the cycle is linear. ``grade`` defaults to zeros (a flat road).
    """

    name: str
    time_s: np.ndarray
    speed_mps: np.ndarray
    grade: np.ndarray | None = field(default=None)
    source: str = ""  # the file it was read from, which its errors name ("": built in code)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise InputError("DriveCycle", "name", "a str", type(self.name).__name__)
        if isinstance(self.source, os.PathLike):
            object.__setattr__(self, "source", os.fspath(self.source))
        if not isinstance(self.source, str):  # its errors name it, as the file the cycle was read from
            raise InputError("DriveCycle", "source", "a str or a path (the file it was read from)",
                             type(self.source).__name__)
        where = self.origin
        time = _frozen(where, "time_s", self.time_s)
        speed = _frozen(where, "speed_mps", self.speed_mps)
        grade = _frozen(where, "grade", _read_only(np.zeros(time.shape)) if self.grade is None else self.grade)
        if time.ndim != 1 or time.size < 2:
            raise InputError(where, "time_s", "a 1-D array of at least two times", got=time.shape)
        if speed.shape != time.shape or grade.shape != time.shape:
            raise InputError(where, "speed_mps/grade", f"arrays of shape {time.shape}",
                             got=(speed.shape, grade.shape))
        if not (np.isfinite(time).all() and np.isfinite(speed).all() and np.isfinite(grade).all()):
            raise InputError(where, "values", "finite numbers only")
        if time[0] < 0 or not (np.diff(time) > 0).all():
            raise InputError(where, "time_s", "times >= 0 and strictly increasing")
        if (speed < 0).any():
            raise InputError(where, "speed_mps", "speeds >= 0")
        check_steps(where, "time_s (steps between samples)", time.size - 1)
        _check_plausible(where, time, speed, grade)
        if ((speed > 0.0) & (speed < NEGLIGIBLE_SPEED_MPS)).any():
            speed = _frozen(where, "speed_mps", np.where(speed < NEGLIGIBLE_SPEED_MPS, 0.0, speed))
        # object.__setattr__ is the documented way to set fields of a frozen dataclass in __post_init__.
        object.__setattr__(self, "time_s", time)
        object.__setattr__(self, "speed_mps", speed)
        object.__setattr__(self, "grade", grade)

    @property
    def origin(self) -> str:
        """What its errors name: the file it was read from, else its name."""
        return self.source or self.name

    @property
    def duration_s(self) -> float:
        """Last time minus first time, s."""
        return float(self.time_s[-1] - self.time_s[0])

    @property
    def distance_m(self) -> float:
        """Distance driven, m: the trapezoidal integral of speed, exact for a piecewise-linear trace
        (in pieces, so that a long cycle's integral needs no temporary arrays as long as it)."""
        last = self.time_s.size - 1
        return float(sum(np.trapezoid(self.speed_mps[i:i + INTEGRAL_PIECE + 1], self.time_s[i:i + INTEGRAL_PIECE + 1])
                         for i in range(0, last, INTEGRAL_PIECE)))

    @property
    def mean_speed_mps(self) -> float:
        """Distance over duration (stops included), m/s."""
        return self.distance_m / self.duration_s

    @property
    def max_speed_mps(self) -> float:
        """Highest speed, m/s."""
        return float(self.speed_mps.max())

    @property
    def positive_kinetic_energy_mps2(self) -> float:
        """The positive kinetic energy the trace asks per unit of distance, PKE = Σ max(v²ᵢ₊₁ − v²ᵢ, 0)/x,
        m/s² (Ericsson, "Independent driving pattern factors and their influence on fuel-use and
        exhaust emission factors", Transp. Res. D 6(5), 2001: twice the kinetic energy per kg the
        accelerations add, per metre); 0 for a cycle that does not move."""
        return _positive_kinetic_energy(self.time_s, self.speed_mps)

    @property
    def fluctuation(self) -> float:
        """How much kinetic energy the trace's changes within a second add: its PKE over the PKE of
        its means over a second at its own samples, less 1; 0 where the means ask as much, and for
        a cycle shorter than ten seconds or sampled a second apart or more (it has no changes
        within a second). 0 to 0.067 for the shipped cycles sampled at 0.1 to 0.5 s; a logged
        speed's noise at 10 Hz makes it large (0.02 m/s of noise on UDDS, 0.27; 0.15 m/s, 3.6)."""
        if self.duration_s < 10.0 * FLUCTUATION_WINDOW_S or self.sample_spacing_s >= FLUCTUATION_WINDOW_S:
            return 0.0
        smooth = _positive_kinetic_energy(self.time_s, _window_means(self.time_s, self.speed_mps, FLUCTUATION_WINDOW_S))
        return max(self.positive_kinetic_energy_mps2 / smooth - 1.0, 0.0) if smooth > 0.0 else 0.0

    @property
    def sample_spacing_s(self) -> float:
        """The median time between samples, s."""
        return float(np.median(np.diff(self.time_s)))

    def longest_gap(self) -> tuple[int, int]:
        """(the sample before the longest of its pieces over ``GAP_WARNING_S`` s along which the
        speed changes, how many such pieces it has); (-1, 0) for a cycle without one."""
        steps = np.diff(self.time_s)
        gaps = (steps > GAP_WARNING_S) & (self.speed_mps[1:] != self.speed_mps[:-1])
        count = int(np.count_nonzero(gaps))
        return (int(np.argmax(np.where(gaps, steps, 0.0))), count) if count else (-1, 0)

    def smoothed(self, window_s: float, name: str | None = None) -> DriveCycle:
        """The cycle with each speed and grade its mean over ``window_s`` s centred on its time
        (for the speed: the distance the trace covers in the window over the window's length),
        the window narrowed near the ends to stay centred (the first and last samples are kept: a
        cycle that starts or ends at rest still does). At the cycle's own times, and where two
        samples lie more than a quarter of the window apart (a trace given at its breakpoints),
        at times between them, so that a stop or a cruise between breakpoints keeps its speed
        but within half a window of its ends. For a log whose noise a driver would not follow (a
        GPS or wheel-speed log at 10 Hz, a grade from its altitude): a step below a second drives
        every wiggle of it. A steady speed or acceleration, a constant grade or a steady change of
        it are unchanged. The window is at least ``MIN_SMOOTHING_WINDOW_S`` and at most a tenth
        of the cycle (a longer one, narrowed at both ends, no longer keeps its distance: UDDS
        smoothed over all of it lost 5 %). Named ``name``, else after the cycle and the window."""
        window_s = _seconds(self.origin, "window_s", window_s)
        longest = 0.1 * self.duration_s
        if not (np.isfinite(window_s) and MIN_SMOOTHING_WINDOW_S <= window_s <= longest):
            raise InputError(self.origin, "window_s", f"a smoothing window of seconds from {MIN_SMOOTHING_WINDOW_S:g} "
                             f"to a tenth of the cycle, {longest:g} s", window_s)
        time = _refined(self.origin, self.time_s, 0.25 * window_s)
        speed, grade = (np.interp(time, self.time_s, values) for values in (self.speed_mps, self.grade))
        speed = np.maximum(_window_means(time, speed, window_s), 0.0)
        grade = _window_means(time, grade, window_s) if self.grade.any() else None
        warn_if_gaps(self, stacklevel=3)  # the smoothed cycle has samples across a gap: a run of it sees none
        return DriveCycle(name or f"{self.name} smoothed over {window_s:g} s", time, speed, grade, self.source)

    def speed_at(self, t_s: float | np.ndarray) -> float | np.ndarray:
        """Speed (m/s) at time(s) ``t_s`` (s), linear between samples and held at the ends."""
        if np.asarray(t_s).dtype.kind not in "iuf":
            raise InputError(self.origin, "t_s", "a number of seconds or an array of them", type(t_s).__name__)
        speed = np.interp(t_s, self.time_s, self.speed_mps)
        return float(speed) if np.ndim(speed) == 0 else speed

    def resample(self, dt_s: float) -> DriveCycle:
        """The cycle on a uniform grid of step ``dt_s`` (s) from the first time on.

        The last time is kept when it falls on the grid; otherwise the grid stops just before it.
        """
        dt_s = _seconds(self.origin, "dt_s", dt_s)
        if not (np.isfinite(dt_s) and dt_s > 0):
            raise InputError(self.origin, "dt_s", "a positive finite time step in s", got=dt_s)
        steps = self.duration_s / dt_s
        what = f"steps of {dt_s:g} s over {self.duration_s:g} s"
        if not np.isfinite(steps):  # a step of a few ulps: infinitely many, no count to make an int of
            check_steps(self.origin, what, steps)
        count = int(np.floor(steps + 1e-9 * max(1.0, steps))) + 1  # tolerance: 0.7 / 0.1 is 6.999...
        check_steps(self.origin, what, count - 1)  # before allocating
        if count < 2:
            raise InputError(self.origin, "time_s", f"a cycle at least one time step ({dt_s:g} s) long",
                             self.duration_s)
        time = np.arange(count, dtype=np.float64)  # scaled in place: no temporaries as long as the grid
        time *= dt_s
        time += self.time_s[0]
        if np.isclose(time[-1], self.time_s[-1], rtol=0, atol=1e-9 * max(1.0, self.duration_s)):
            time[-1] = self.time_s[-1]  # land exactly on the endpoint, not a rounding error beside it
        inside = int(np.searchsorted(time, self.time_s[-1], side="right"))
        if inside < time.size:
            time = time[:inside].copy()
        flat = not self.grade.any()  # a flat road's zeros cost no memory until written (calloc)
        return DriveCycle(self.name, _read_only(time), _read_only(np.interp(time, self.time_s, self.speed_mps)),
                          None if flat else _read_only(np.interp(time, self.time_s, self.grade)), self.source)

    def segment(self, t_start_s: float, t_end_s: float, name: str | None = None) -> DriveCycle:
        """The part between ``t_start_s`` and ``t_end_s`` (s), with time re-based to start at 0.

        Samples inside the interval are kept; the two ends are interpolated when they fall between samples.
        """
        first, last = self.time_s[0], self.time_s[-1]
        t_start_s, t_end_s = _seconds(self.origin, "t_start_s", t_start_s), _seconds(self.origin, "t_end_s", t_end_s)
        if not (first <= t_start_s < t_end_s <= last):
            raise InputError(self.origin, "segment", f"{moment(first)} <= t_start_s < t_end_s <= {moment(last)}",
                             got=(t_start_s, t_end_s))
        inside = self.time_s[(self.time_s > t_start_s) & (self.time_s < t_end_s)]
        time = np.concatenate(([t_start_s], inside, [t_end_s]))
        speed, grade = (np.interp(time, self.time_s, values) for values in (self.speed_mps, self.grade))
        return DriveCycle(name or f"{self.name}[{t_start_s:g}:{t_end_s:g}]", time - t_start_s, speed, grade,
                          self.source)

    @classmethod
    def concatenate(cls, name: str, parts: Sequence[DriveCycle]) -> DriveCycle:
        """Join cycles end to end: the result starts at the first part's first time.

        Each later part is shifted so that its first sample comes one of its own first steps
        after the previous part's last sample (e.g. UDDS ending at 1369 s, then the next part
        starting at 1370 s), so no time repeats. Speeds are joined as they are: parts that end
        and start at rest, as standard phases do, join smoothly.
        """
        if not isinstance(name, str):
            raise InputError(ARGUMENT, "name", "the joined cycle's name, as text", type(name).__name__)
        if isinstance(parts, str) or not isinstance(parts, Sequence) or not parts \
                or not all(isinstance(part, DriveCycle) for part in parts):
            raise InputError(name, "parts", "a sequence of at least one DriveCycle", type(parts).__name__)
        times, end = [parts[0].time_s], parts[0].time_s[-1]
        for part in parts[1:]:
            first_step = part.time_s[1] - part.time_s[0]
            times.append(part.time_s - part.time_s[0] + end + first_step)
            end = times[-1][-1]
        return cls(name, np.concatenate(times), np.concatenate([p.speed_mps for p in parts]),
                   np.concatenate([p.grade for p in parts]))

    def stats(self) -> dict[str, str | float | int]:
        """Summary in SI units: name, duration_s, distance_m, mean_speed_mps, max_speed_mps, points."""
        return {
            "name": self.name,
            "duration_s": self.duration_s,
            "distance_m": self.distance_m,
            "mean_speed_mps": self.mean_speed_mps,
            "max_speed_mps": self.max_speed_mps,
            "points": int(self.time_s.size),
        }


concatenate = DriveCycle.concatenate


def _positive_kinetic_energy(time: np.ndarray, speed: np.ndarray) -> float:
    """PKE, m/s², of a piecewise-linear trace (``DriveCycle.positive_kinetic_energy_mps2``)."""
    distance = float(np.sum(0.5 * (speed[1:] + speed[:-1]) * np.diff(time)))
    if distance <= 0.0:
        return 0.0
    gains = np.diff(speed * speed)
    return float(gains[gains > 0.0].sum() / distance)


def _refined(origin: str, time: np.ndarray, spacing_s: float) -> np.ndarray:
    """``time`` with times added, evenly, between any two more than ``spacing_s`` apart."""
    steps = np.diff(time)
    pieces = np.maximum(np.ceil(steps / spacing_s), 1.0)
    if (pieces == 1.0).all():
        return time
    count = float(pieces.sum())  # counted in floats: a gap of 1e18 s is past any integer's reach
    check_steps(origin, f"time_s (samples {spacing_s:g} s apart at most, a quarter of the window)",
                int(count) if count < 2.0 ** 62 else count)
    pieces = pieces.astype(np.int64)
    step = np.repeat(np.arange(steps.size), pieces)  # the step each new time lies in
    within = np.arange(int(count)) - np.repeat(np.cumsum(pieces) - pieces, pieces)  # 0 .. its pieces − 1
    return np.append(time[step] + within * (steps[step] / pieces[step]), time[-1])


def _window_means(time: np.ndarray, values: np.ndarray, window_s: float) -> np.ndarray:
    """``values``, piecewise linear in ``time``, each replaced by their exact mean over ``window_s``
    centred on its time (the integral over the window, over its length), the window narrowed near
    the ends to stay centred: the first and last values are kept."""
    half = np.minimum(np.minimum(time - time[0], time[-1] - time), 0.5 * window_s)
    inside = half > 0.0
    steps = np.diff(time)
    integral = np.concatenate(([0.0], np.cumsum(0.5 * (values[1:] + values[:-1]) * steps)))

    def integral_to(t: np.ndarray) -> np.ndarray:
        i = np.clip(np.searchsorted(time, t, side="right") - 1, 0, time.size - 2)
        h = t - time[i]
        return integral[i] + h * (values[i] + 0.5 * h * (values[i + 1] - values[i]) / steps[i])

    means = values.copy()
    t, h = time[inside], half[inside]
    means[inside] = (integral_to(t + h) - integral_to(t - h)) / (2.0 * h)
    return means


def _check_plausible(name: str, time: np.ndarray, speed: np.ndarray, grade: np.ndarray) -> None:
    """Speeds and accelerations a road vehicle could be asked for, grades a road could have."""
    fastest = int(np.argmax(speed))
    if speed[fastest] > MAX_SPEED_MPS:
        raise InputError(name, f"speed_mps (at {moment(time[fastest])} s)", f"speeds up to {MAX_SPEED_MPS:g} m/s",
                         float(speed[fastest]))
    with np.errstate(over="ignore"):  # a step of a few ulps overflows to inf, which is refused below
        acceleration = np.abs(np.diff(speed) / np.diff(time))
    steepest = int(np.argmax(acceleration))
    if acceleration[steepest] > MAX_ACCELERATION_MPS2:
        raise InputError(name, f"speed_mps (from {moment(time[steepest])} to {moment(time[steepest + 1])} s)",
                         f"accelerations up to {MAX_ACCELERATION_MPS2:g} m/s² between samples (are the times "
                         "in seconds?)", float(acceleration[steepest]))
    if (speed.min() <= NEGLIGIBLE_SPEED_MPS and speed[fastest] >= LAUNCH_SPEED_MPS
            and acceleration[steepest] < MIN_PEAK_ACCELERATION_MPS2):
        raise InputError(name, "time_s", f"an acceleration of at least {MIN_PEAK_ACCELERATION_MPS2:g} m/s² somewhere "
                         f"between samples, from rest to {speed[fastest]:g} m/s (are the times in seconds, not "
                         "milliseconds?)", float(f"{acceleration[steepest]:.6g}"))  # not 0.001475232000000001
    if max(grade.max(), -grade.min()) > MAX_GRADE_ANY:  # no |grade| array: a flat road's zeros stay unwritten
        at = int(np.argmax(np.abs(grade)))
        raise InputError(name, f"grade (at {moment(time[at])} s)",
                         f"a grade from {-MAX_GRADE_ANY:g} to {MAX_GRADE_ANY:g}", float(grade[at]))


def warned_as(cycle: DriveCycle) -> str:
    """How a warning names a cycle: its file, and its name where the file does not say it."""
    return cycle.origin if cycle.name in cycle.origin else f"{cycle.origin} ({cycle.name})"


def warn_if_gaps(cycle: DriveCycle, stacklevel: int) -> None:
    """A ``CycleGapWarning`` for a cycle with samples more than ``GAP_WARNING_S`` apart and a
    different speed at each (``DriveCycle.longest_gap``), naming the longest such gap; given by a
    run of the cycle and by its smoothing, which fills the gap. ``stacklevel``: warnings.warn's,
    the frame counted from this function's."""
    before, count = cycle.longest_gap()
    if count == 0:
        return
    (start, end), (v_start, v_end) = cycle.time_s[before:before + 2], cycle.speed_mps[before:before + 2]
    others = f" (and {count - 1} more such)" if count > 1 else ""
    warnings.warn(CycleGapWarning(
        f"{warned_as(cycle)}: time_s: no sample from {moment(start)} to {moment(end)} s ({end - start:.6g} s){others}, "
        f"where the speed goes from {v_start:.3g} to {v_end:.3g} m/s: a logger's dropout? A run drives a straight "
        "line across it: split the log there (DriveCycle.segment) unless the car drove so"),
        stacklevel=stacklevel)
