"""Component models and controllers, called directly, against their equations and the shipped data.

Data: NREL ADVISOR 2003 Insight files (FC_INSIGHT, MC_INSIGHT_draft, ESS_NIMH6, PTC_INSIGHT,
TX_5SPD_SI_INSIGHT), see src/hevsim/vehicles/data and the data provenance notes. Road-load
constants and equation numbers: the thesis "Modelling and simulation of hybrid electric vehicle"
(its eqs. 22-24 and the power-management rules of its §4.3).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import hevsim
from hevsim.components import battery, engine, motor, transmission, vehicle
from hevsim.components.interpolation import KNOTS, cell, cell_near, grid, interp1, interp2, interp2_page
from hevsim.powertrains import crank, ima_hybrid
from hevsim.powertrains.ima_hybrid import P, S, U, honda_ima, thesis_rules
from hevsim.units import MPS_PER_KMH, MPS_PER_MPH, RAD_S_PER_RPM
from ..helpers import edit, spec, write_vehicle

INSIGHT = hevsim.load_vehicle("insight2000")
THESIS = hevsim.load_vehicle("thesis")
MAPS = INSIGHT.maps


# --- interpolation ------------------------------------------------------------------------------

# Small tables with exactly representable values, so "exact" and "linear" can be checked to the bit.
X = np.array([0.0, 1.0, 3.0, 7.0])
Y = np.array([-2.0, 0.0, 2.0])
V1 = np.array([1.0, 3.0, -1.0, 5.0])
T2 = np.array([[0.0, 1.0, 4.0], [2.0, 3.0, 8.0], [-4.0, 0.0, 16.0], [1.0, 5.0, 9.0]])
PAGES = np.stack([T2, 10.0 * T2, -T2])
GX, GY = grid(X), grid(Y)


def test_a_grid_is_its_knots_and_the_reciprocals_of_its_widths() -> None:
    np.testing.assert_array_equal(GX, [[0.0, 1.0, 3.0, 7.0], [1.0, 0.5, 0.25, 0.0]])
    knots = MAPS.gearbox_torque_nm[KNOTS]
    np.testing.assert_allclose(MAPS.gearbox_torque_nm[1, :-1] * np.diff(knots), 1.0, rtol=1e-15)


def test_interp1_exact_at_grid_points_linear_between_and_clamped() -> None:
    """Piecewise-linear look-up: exact at knots, midpoint = mean, held outside the grid."""
    assert [interp1(GX, V1, x, 0)[0] for x in X] == list(V1)
    for i in range(len(X) - 1):
        for t in (0.25, 0.5, 0.75):
            x = X[i] + t * (X[i + 1] - X[i])
            assert interp1(GX, V1, x, 0)[0] == pytest.approx(V1[i] + t * (V1[i + 1] - V1[i]), abs=1e-15)
    assert interp1(GX, V1, -10.0, 0)[0] == V1[0]
    assert interp1(GX, V1, 100.0, 0)[0] == V1[-1]


def test_search_from_any_starting_cell_finds_the_bisection_cell() -> None:
    """The look-ups start from the cell read a step before; wherever they start, the cell and
    fraction found are bisection's, at knots, between them and outside the grid."""
    torques = MAPS.gearbox_torque_nm  # 52 uneven knots
    knots = torques[KNOTS]
    points = np.concatenate([knots, 0.5 * (knots[1:] + knots[:-1]), [-1e4, 1e4, np.nextafter(knots[-1], 0.0)]])
    for x in points:
        expected = cell(torques, x)
        for start in range(knots.size - 1):
            assert cell_near(torques, x, start) == expected
        assert interp1(torques, knots, x, start)[1] == expected[0]


def test_interp2_and_page_exact_at_grid_points() -> None:
    """Bilinear look-up returns the table itself at every (x, y) node, on every page."""
    for i, x in enumerate(X):
        for j, y in enumerate(Y):
            assert interp2(GX, GY, T2, x, y, (0, 0))[0] == T2[i, j]
            for page in range(PAGES.shape[0]):
                assert interp2_page(GX, GY, PAGES, page, x, y, (0, 0))[0] == PAGES[page, i, j]


def test_interp2_bilinear_between_and_clamped_outside() -> None:
    """Inside a cell: (1-tx)(1-ty)·a + ...; outside: the edge value (clamped in both axes)."""
    tx, ty = 0.25, 0.75
    x, y = 1.0 + tx * 2.0, -2.0 + ty * 2.0  # cell i = 1, j = 0
    expected = ((1 - tx) * (1 - ty) * T2[1, 0] + (1 - tx) * ty * T2[1, 1]
                + tx * (1 - ty) * T2[2, 0] + tx * ty * T2[2, 1])
    assert interp2(GX, GY, T2, x, y, (0, 0))[0] == pytest.approx(expected, abs=1e-14)
    assert interp2_page(GX, GY, PAGES, 1, x, y, (0, 0))[0] == pytest.approx(10.0 * expected, abs=1e-13)
    # Linear along an edge: halfway between two nodes at fixed y.
    assert interp2(GX, GY, T2, 5.0, 2.0, (0, 0))[0] == pytest.approx(0.5 * (T2[2, 2] + T2[3, 2]))
    for (x, y), (i, j) in {(-1.0, -5.0): (0, 0), (99.0, 99.0): (3, 2), (-1.0, 99.0): (0, 2),
                           (99.0, 0.0): (3, 1), (3.0, -9.0): (2, 0)}.items():
        assert interp2(GX, GY, T2, x, y, (0, 0))[0] == T2[i, j]
        assert interp2_page(GX, GY, PAGES, 2, x, y, (0, 0))[0] == PAGES[2, i, j]


# --- engine (ADVISOR FC_INSIGHT: ANL test data of the 1.0 L Insight engine) -----------------------

def fuel(speed: float, torque: float) -> float:
    return engine.fuel_rate(speed, torque, MAPS.fuel_speed_rad_s, MAPS.fuel_torque_nm, MAPS.fuel_rate_g_s, (0, 0))[0]


def test_fuel_rate_equals_the_map_at_every_grid_point() -> None:
    """insight_engine_fuel_map.csv, 12 x 12 (speed x torque), reproduced exactly at its nodes."""
    assert MAPS.fuel_rate_g_s.shape == (12, 12)
    for i, w in enumerate(MAPS.fuel_speed_rad_s[KNOTS]):
        for j, t in enumerate(MAPS.fuel_torque_nm[KNOTS]):
            assert fuel(w, t) == MAPS.fuel_rate_g_s[i, j]


def test_peak_brake_efficiency_matches_advisor() -> None:
    """FC_INSIGHT (ANL data): peak T·ω/(ṁ·LHV) 39.6 % ±0.1 pt at 2218 rpm, 60.6 N·m; LHV 42 600 J/g."""
    lhv = INSIGHT.parameters[P.FUEL_LHV_J_PER_G]
    assert lhv == 42600.0
    speed, torque = np.meshgrid(MAPS.fuel_speed_rad_s[KNOTS], MAPS.fuel_torque_nm[KNOTS], indexing="ij")
    rates = np.vectorize(fuel)(speed, torque)
    efficiency = speed * torque / (rates * lhv)
    i, j = np.unravel_index(np.argmax(efficiency), efficiency.shape)
    assert efficiency[i, j] == pytest.approx(0.396, abs=0.001)
    assert MAPS.fuel_speed_rad_s[KNOTS, i] / RAD_S_PER_RPM == pytest.approx(2218.0, abs=0.5)
    assert MAPS.fuel_torque_nm[KNOTS, j] == pytest.approx(60.6, abs=0.05)
    assert INSIGHT.peak_brake_efficiency == pytest.approx(efficiency[i, j], rel=1e-12)  # the same nodes


@pytest.mark.parametrize("i", [0, 3, 7, 11])
def test_fuel_rate_below_the_map_is_the_willans_line_and_never_negative(i: int) -> None:
    """Below 7.59 N·m the rate continues the lowest map segment (affine in T), floored at 0."""
    w = MAPS.fuel_speed_rad_s[KNOTS, i]
    t0, t1 = MAPS.fuel_torque_nm[KNOTS, :2]
    f0, f1 = MAPS.fuel_rate_g_s[i, :2]
    slope = (f1 - f0) / (t1 - t0)
    for torque in (5.0, 0.0, -3.0):
        assert fuel(w, torque) == pytest.approx(max(f0 + slope * (torque - t0), 0.0), rel=1e-12)
    assert fuel(w, 0.0) > 0.0  # a fired engine at zero brake torque burns its idle fuel
    sweep = [fuel(w, t) for t in np.linspace(-500.0, t0, 101)]
    assert min(sweep) >= 0.0
    assert fuel(w, -500.0) == 0.0


def test_fuel_rate_between_speeds_below_the_map_is_never_negative() -> None:
    """Off-grid speeds and negative torques: still a rate, ≥ 0."""
    for w in np.linspace(50.0, 700.0, 27):
        for t in np.linspace(-200.0, 10.0, 22):
            assert fuel(w, t) >= 0.0


def test_torque_curves_on_the_curves_and_no_full_load_from_max_speed() -> None:
    """fc_max_trq and fc_ctrq at their speeds; full load 0 at and above the governed speed (6000 rpm)."""
    speeds, curve, closed = MAPS.engine_speed_rad_s, MAPS.engine_full_load_nm, MAPS.engine_closed_throttle_nm
    w_max = INSIGHT.parameters[P.ENGINE_MAX_SPEED_RAD_S]
    below = speeds[KNOTS] < w_max
    assert below.sum() == 11
    for w, t, t_ct in zip(speeds[KNOTS][below], curve[below], closed[below]):
        assert engine.torque_curves(w, speeds, curve, closed, w_max, 0)[:2] == (t, t_ct)
    assert curve[0] == pytest.approx(77.146044)  # 56.9 lb·ft at 800 rpm
    for w in (w_max, w_max + 1e-9, 2.0 * w_max):
        assert engine.torque_curves(w, speeds, curve, closed, w_max, 0)[0] == 0.0


NO_MACHINE = (MAPS.engine_speed_rad_s, MAPS.engine_full_load_nm, 0.0)  # a zero torque scale: no machine


@pytest.mark.parametrize("torque, expected_rpm", [
    (60.0, 1000.0),    # the curve gives it at the launch speed: launched there
    (77.8, 1000.0),
    (200.0, 4582.0),   # beyond the curve's peak (90.8 N·m): there, the most a slipping clutch passes
])
def test_launch_speed_is_the_launch_speed_or_the_peak_torque_speed(torque: float, expected_rpm: float) -> None:
    """FC_INSIGHT's full-load curve: 77.89 N·m at 1000 rpm, peaking at 90.84 N·m at 4582 rpm."""
    launch = crank.launch_speed(INSIGHT.parameters, MAPS, torque, 0.0, NO_MACHINE, 1000.0 * RAD_S_PER_RPM)
    assert launch == pytest.approx(expected_rpm * RAD_S_PER_RPM, rel=1e-4)


@pytest.mark.parametrize("torque", [78.0, 80.0, 85.0, 90.0, 90.8])
def test_a_launch_between_rises_just_as_far_as_the_torque_asks(torque: float) -> None:
    """Between the launch speed's 77.89 N·m and the peak's 90.84: the lowest speed at which the
    full-load curve gives the torque, so that the speed rises continuously with the torque."""
    p, lowest = INSIGHT.parameters, 1000.0 * RAD_S_PER_RPM
    speed = crank.launch_speed(p, MAPS, torque, 0.0, NO_MACHINE, lowest)
    assert lowest < speed < 4582.0 * RAD_S_PER_RPM
    assert crank.crank_most_nm(p, MAPS, speed, 0.0, NO_MACHINE) == pytest.approx(torque, abs=1e-5)
    slower = np.linspace(lowest, speed * (1.0 - 1e-6), 200)
    assert all(crank.crank_most_nm(p, MAPS, w, 0.0, NO_MACHINE) < torque for w in slower)


def test_launch_speed_is_continuous_in_the_torque() -> None:
    p, lowest = INSIGHT.parameters, 1000.0 * RAD_S_PER_RPM
    torques = np.linspace(70.0, 90.8, 2000)
    speeds = np.array([crank.launch_speed(p, MAPS, t, 0.0, NO_MACHINE, lowest) for t in torques])
    assert (np.diff(speeds) >= 0.0).all()
    assert np.abs(np.diff(speeds)).max() < 5.0  # rad/s per 0.01 N·m: no jump (the old rule's was 375)


def test_launch_speed_never_reaches_the_governed_speed() -> None:
    """A curve rising to the governed speed: the peak is taken below it, where full load is."""
    curve = np.array([50.0, 80.0, 120.0])
    maps = MAPS._replace(engine_speed_rad_s=grid([100.0, 300.0, 600.0]), engine_full_load_nm=curve)
    for governed, peak in ((600.0, 300.0), (601.0, 600.0)):
        p = INSIGHT.parameters.copy()
        p[P.ENGINE_MAX_SPEED_RAD_S] = governed
        assert crank.launch_speed(p, maps, 200.0, 0.0, NO_MACHINE, 100.0) == peak


def test_a_machine_on_the_crank_launches_at_the_cranks_peak_torque() -> None:
    """MC_INSIGHT_draft gives its 46.5 N·m up to about 2,000 rpm and 10 kW above: with its full
    torque asked, the crank (engine + machine) gives the most at 1,745 rpm (80.7 + 46.5 N·m),
    where the engine alone peaks, at 4,582 rpm (90.8 + 20.9). Asked less than the crank gives at
    the launch speed, it launches there; asked to load the crank (charging), the machine adds
    nothing, and its charge gives way to the launch."""
    p = INSIGHT.parameters
    most = ima_hybrid.motor_torque_limit(p, MAPS, 0.0, np.zeros(ima_hybrid.CELLS, dtype=np.int64))
    machine = ima_hybrid.machine_curve(p, MAPS)
    lowest = 1000.0 * RAD_S_PER_RPM
    full = crank.crank_most_nm(p, MAPS, lowest, 0.0, NO_MACHINE)
    assert crank.crank_most_nm(p, MAPS, lowest, most, machine) == pytest.approx(full + most, rel=1e-12)
    assert crank.crank_most_nm(p, MAPS, lowest, -most, machine) == full
    assert crank.launch_speed(p, MAPS, full + 0.5 * most, most, machine, lowest) == lowest
    peak = crank.launch_speed(p, MAPS, 500.0, most, machine, lowest)
    assert peak < 2500.0 * RAD_S_PER_RPM
    assert crank.crank_most_nm(p, MAPS, peak, most, machine) > crank.crank_most_nm(p, MAPS, 4582.0 * RAD_S_PER_RPM,
                                                                                    most, machine)


@pytest.mark.parametrize("running, since_s, expected", [
    (True, 1.25, 0.75),     # 2 s minimum on, 1.25 s on: runs out 0.75 of the way through a 1 s step
    (False, 0.5, 0.5),      # 1 s minimum off, 0.5 s off: half way
    (True, 2.5, math.nan),  # already run out: the step is not cut for it
    (True, 0.5, math.nan),  # runs out after the step
    (False, 0.995, math.nan),  # within 1 % of the step's start: taken at the start
    (True, 1.005, math.nan),   # within 1 % of its end: taken at the end
])
def test_a_minimum_time_cuts_the_step_where_it_runs_out(running: bool, since_s: float, expected: float) -> None:
    share = engine.switch_share(running, since_s, 2.0, 1.0, 1.0)
    assert share == pytest.approx(expected, rel=1e-12, nan_ok=True)


# --- motor (ADVISOR MC_INSIGHT_draft) ----------------------------------------------------------

def test_electrical_power_sign_conventions() -> None:
    """Motoring draws P = Tω/η > Tω; generating delivers |P| = |Tω|·η < |Tω|; ω = 0 draws nothing."""
    t, w, eta = 20.0, 300.0, 0.85
    motoring = motor.electrical_power(t, w, eta)
    generating = motor.electrical_power(-t, w, eta)
    assert motoring == pytest.approx(t * w / eta) and motoring > t * w
    assert generating == pytest.approx(-t * w * eta) and 0.0 > generating > -t * w
    assert motor.electrical_power(t, 0.0, eta) == 0.0
    assert motor.electrical_power(-t, 0.0, eta) == 0.0
    assert motor.electrical_power(0.0, w, eta) == 0.0


@pytest.mark.parametrize("torque", [-40.0, -5.0, 3.0, 46.5])
@pytest.mark.parametrize("speed", [10.0, 250.0, 800.0])
def test_torque_for_electrical_power_inverts_electrical_power(torque: float, speed: float) -> None:
    """T(P(T, ω), ω) = T for both directions of power flow."""
    eta = 0.9
    power = motor.electrical_power(torque, speed, eta)
    assert motor.torque_for_electrical_power(power, speed, eta) == pytest.approx(torque, rel=1e-12)


def test_torque_for_electrical_power_at_standstill_is_zero() -> None:
    """No speed, no torque can be bought with power (avoids P/0)."""
    assert motor.torque_for_electrical_power(5000.0, 0.0, 0.9) == 0.0


def test_motor_efficiency_equals_the_map_at_grid_points() -> None:
    """mc_eff_map (18 speeds x 20 torques, percent/100) at every node; speed sign ignored."""
    speeds, torques, table = MAPS.motor_speed_rad_s, MAPS.motor_torque_nm, MAPS.motor_efficiency
    assert table.shape == (18, 20)
    for i, w in enumerate(speeds[KNOTS]):
        for j, t in enumerate(torques[KNOTS]):
            assert motor.efficiency(w, t, speeds, torques, table, (0, 0))[0] == table[i, j]
            assert motor.efficiency(-w, t, speeds, torques, table, (0, 0))[0] == table[i, j]
    # First row of insight_motor_efficiency_map.csv: 0 rpm, -36 N·m, 54.17 %.
    assert motor.efficiency(0.0, -36.0, speeds, torques, table, (0, 0))[0] == 0.5417


def test_motor_torque_limit_curve() -> None:
    """mc_max_trq: 46.5 N·m up to 2000 rpm, 15.9 N·m at 6000 rpm, held beyond 8500 rpm."""
    def limit(w: float) -> float:
        return motor.torque_limit(w, MAPS.motor_limit_speed_rad_s, MAPS.motor_max_torque_nm, 0)[0]

    assert limit(1000 * RAD_S_PER_RPM) == 46.5
    assert limit(-1000 * RAD_S_PER_RPM) == 46.5
    assert limit(6000 * RAD_S_PER_RPM) == pytest.approx(15.9)
    assert limit(20000 * RAD_S_PER_RPM) == pytest.approx(11.2)


# --- battery (ADVISOR ESS_NIMH6 x 20 modules) --------------------------------------------------

VOC = 20 * 7.6909           # pack Voc at SOC 0.5, V
R_DIS = 20 * 0.0268         # discharge resistance at SOC 0.5, Ω
R_CHG = 20 * 0.0196         # charge resistance at SOC 0.5, Ω


@pytest.mark.parametrize("power, resistance", [(7_000.0, R_DIS), (500.0, R_DIS), (-8_000.0, R_CHG),
                                               (-150.0, R_CHG), (0.0, R_DIS)])
def test_current_satisfies_the_rint_power_equation(power: float, resistance: float) -> None:
    """P = Voc·I − R·I², residual below 1e-9 of |P| (powers inside the 7.6 kW limit at 120 V)."""
    i = battery.current(power, VOC, resistance)
    assert abs(VOC * i - resistance * i * i - power) <= 1e-9 * max(abs(power), 1.0)
    assert math.copysign(1.0, i) == math.copysign(1.0, power) or power == 0.0
    assert VOC - resistance * i > 0.5 * VOC  # the root on the efficient side of matched load


@pytest.mark.parametrize("power", [-5000.0, 0.0, 10_000.0])
def test_current_without_resistance_is_power_over_voltage(power: float) -> None:
    """R = 0 (the thesis's 144 V battery): I = P/Voc."""
    assert battery.current(power, 144.0, 0.0) == pytest.approx(power / 144.0, rel=1e-15, abs=0.0)


@pytest.mark.parametrize("dt", [0.01, 0.1, 1.0])
def test_an_events_draw_does_not_depend_on_the_step(dt: float) -> None:
    """1 kJ drawn over 0.2 s from 150 V and 0.5 Ω: I = 1000/(0.2·150) = 33.3 A, so the cells give
    1000·(1 + 0.5·33.3/150) = 1111.1 J, and store that charge, whatever step the event falls in."""
    chemical_w, stored_a = battery.event_draw(1000.0 / dt, 150.0, 0.5, dt, 0.2)
    assert chemical_w * dt == pytest.approx(1000.0 * (1.0 + 0.5 * (1000.0 / 0.2 / 150.0) / 150.0), rel=1e-12)
    assert stored_a * dt == pytest.approx(chemical_w * dt / 150.0, rel=1e-12)
    assert battery.event_draw(0.0, 150.0, 0.5, dt, 0.2) == (0.0, 0.0)


@pytest.mark.parametrize("min_voltage", [120.0, 50.0])
def test_discharge_limit_puts_terminal_voltage_at_its_floor(min_voltage: float) -> None:
    """At the limit V = Voc − R·I equals max(V_min, Voc/2) (Voc/2: the matched-load maximum)."""
    limit = battery.discharge_power_limit(VOC, R_DIS, min_voltage)
    floor = max(min_voltage, 0.5 * VOC)
    voltage = VOC - R_DIS * battery.current(limit, VOC, R_DIS)
    assert voltage == pytest.approx(floor, rel=1e-6)
    if min_voltage > 0.5 * VOC:  # any more power would drop below the floor
        assert VOC - R_DIS * battery.current(1.01 * limit, VOC, R_DIS) < min_voltage


def test_charge_limit_puts_terminal_voltage_at_its_ceiling() -> None:
    """Charging at the limit gives V = V_max (180 V); more would exceed it; none if Voc ≥ V_max."""
    limit = battery.charge_power_limit(VOC, R_CHG, 180.0)
    assert limit > 0.0
    voltage = VOC - R_CHG * battery.current(-limit, VOC, R_CHG)
    assert voltage == pytest.approx(180.0, rel=1e-9)
    assert VOC - R_CHG * battery.current(-1.01 * limit, VOC, R_CHG) > 180.0
    assert battery.charge_power_limit(185.0, R_CHG, 180.0) == 0.0


def test_power_limits_without_resistance_are_unbounded() -> None:
    """R = 0: the voltage never moves, so neither limit binds."""
    assert battery.discharge_power_limit(144.0, 0.0, 100.0) == math.inf
    assert battery.charge_power_limit(144.0, 0.0, 180.0) == math.inf


def test_soc_after_lands_on_an_edge_crossed_by_round_off_only() -> None:
    assert battery.soc_after(0.3, -0.1 - 1e-15, 0.2, 0.8) == 0.2
    assert battery.soc_after(0.0, -1e-17, 0.0, 1.0) == 0.0
    assert battery.soc_after(0.7, 0.1 + 1e-15, 0.2, 0.8) == 0.8
    assert battery.soc_after(0.3, -0.1 - 1e-9, 0.2, 0.8) < 0.2  # a real overshoot is left to be seen
    assert battery.soc_after(0.5, 0.01, 0.2, 0.8) == 0.51


def test_soc_rate_coulombic_efficiency_only_on_charge() -> None:
    """ESS_NIMH6: 6.0 A·h, coulombic efficiency 0.905 on charge; dSOC/dt = −I/(3600·6) on discharge."""
    p = INSIGHT.parameters
    capacity, eta = p[P.BATTERY_CAPACITY_AH], p[P.BATTERY_COULOMBIC_EFFICIENCY]
    assert (capacity, eta) == (6.0, 0.905)
    assert battery.soc_rate(10.0, capacity, eta) == pytest.approx(-10.0 / (3600.0 * 6.0), rel=1e-15)
    assert battery.soc_rate(-10.0, capacity, eta) == pytest.approx(0.905 * 10.0 / (3600.0 * 6.0), rel=1e-15)
    assert battery.soc_rate(0.0, capacity, eta) == 0.0


# --- transmission (ADVISOR PTC_INSIGHT speed-dependent shift points) ---------------------------

UP = MAPS.upshift_speeds_mps


@pytest.mark.parametrize("kmh, gear", [(24.0, 1), (40.0, 2), (64.0, 3), (75.0, 4)])
def test_gear_for_speed_at_the_shift_points(kmh: float, gear: int) -> None:
    """Gear k+1 (0-based index) from exactly the upshift speed; the lower gear just below it."""
    v = kmh * MPS_PER_KMH
    assert transmission.gear_for_speed(v, UP) == gear
    assert transmission.gear_for_speed(np.nextafter(v, 0.0), UP) == gear - 1
    assert transmission.gear_for_speed(v + 1e-6, UP) == gear


def test_gear_for_speed_at_rest_and_far_above() -> None:
    """First gear at 0 km/h; fifth (index 4) at any speed above 75 km/h."""
    assert transmission.gear_for_speed(0.0, UP) == 0
    assert transmission.gear_for_speed(50.0, UP) == 4


def test_wheel_torque_while_rolling_is_ratio_times_input_minus_loss() -> None:
    """T_w = N·T_in − T_loss, whichever way the torque flows (loss always opposes motion)."""
    n = 3.46 * 3.21
    assert transmission.wheel_torque(50.0, n, 20.0, 10.0) == pytest.approx(n * 50.0 - 20.0)
    assert transmission.wheel_torque(-10.0, n, 5.0, 10.0) == pytest.approx(-n * 10.0 - 5.0)


@pytest.mark.parametrize("input_nm, loss, expected", [(50.0, 20.0, 3.46 * 3.21 * 50.0 - 20.0),
                                                      (1.0, 20.0, 0.0), (-30.0, 5.0, 0.0), (0.0, 5.0, 0.0)])
def test_wheel_torque_at_standstill_never_pushes_backwards(input_nm: float, loss: float, expected: float) -> None:
    """At rest the loss is static friction: it can hold the car, not drive it in reverse."""
    out = transmission.wheel_torque(input_nm, 3.46 * 3.21, loss, 0.0)
    assert out == pytest.approx(expected)
    assert out >= 0.0


def test_gearbox_loss_torque_is_never_negative() -> None:
    """Loss look-up on the Insight map (tx_insight_26_50_5), floored at 0 over a sweep."""
    for gear in range(5):
        for w in (0.0, 3.0, 55.0, 250.0):
            for t in (-800.0, -40.0, 0.0, 7.0, 900.0):
                assert transmission.loss_torque(gear, w, t, MAPS.gearbox_speed_rad_s, MAPS.gearbox_torque_nm,
                                                MAPS.gearbox_loss_nm, (0, 0))[0] >= 0.0


# --- vehicle (thesis eqs. 22-24 with its constants) --------------------------------------------

def test_rolling_resistance_on_the_flat_thesis_eq_23() -> None:
    """R_x = f_r·M·g = 0.013·1500·9.8 = 191.1 N; on a grade ×cos θ."""
    assert vehicle.rolling_resistance(1500.0, 9.8, 0.013, 0.0) == pytest.approx(191.1, rel=1e-12)
    assert vehicle.rolling_resistance(1500.0, 9.8, 0.013, 0.1) == pytest.approx(191.1 * math.cos(math.atan(0.1)))


def test_aerodynamic_drag_thesis_eq_24() -> None:
    """D_a = ½ρAC_dv² = 0.5·1.205·1.9·0.25·20² = 114.475 N."""
    assert vehicle.aerodynamic_drag(20.0, 1.205, 0.25, 1.9) == pytest.approx(114.475, rel=1e-12)
    assert vehicle.aerodynamic_drag(0.0, 1.205, 0.25, 1.9) == 0.0


def test_grade_force_sign() -> None:
    """M·g·sin θ: positive uphill, negative downhill, zero on the flat."""
    up = vehicle.grade_force(1000.0, 9.81, 0.05)
    assert up == pytest.approx(1000.0 * 9.81 * math.sin(math.atan(0.05)))
    assert vehicle.grade_force(1000.0, 9.81, -0.05) == pytest.approx(-up)
    assert vehicle.grade_force(1000.0, 9.81, 0.0) == 0.0


@pytest.mark.parametrize("gear_ratio", [3.46, 1.75, 1.1, 0.86, 0.71])
def test_effective_mass_with_thesis_mass_factor_eq_22(gear_ratio: float) -> None:
    """M_eff = M·(1.04 + 0.0025·N²), N the overall ratio (final drive 3.21)."""
    n = gear_ratio * 3.21
    assert vehicle.effective_mass(1500.0, n, 0.04, 0.0025, 0.0, 0.0, 0.275) == pytest.approx(
        1500.0 * (1.04 + 0.0025 * n * n), rel=1e-12)


def test_effective_mass_with_inertias() -> None:
    """M_eff = M + (J_wheels + J_crank·N²)/r² (Insight: WH_INSIGHT wheels, engine + rotor on the crank)."""
    p = INSIGHT.parameters
    n = 3.46 * 3.21
    j_w, j_c, r = p[P.WHEEL_INERTIA_KG_M2], p[P.CRANK_INERTIA_KG_M2], p[P.WHEEL_RADIUS_M]
    expected = 1000.0 + (j_w + j_c * n * n) / r**2
    assert vehicle.effective_mass(1000.0, n, 0.0, 0.0, j_w, j_c, r) == pytest.approx(expected, rel=1e-12)
    # Clutch open: only the wheels count.
    assert vehicle.effective_mass(1000.0, n, 0.0, 0.0, j_w, 0.0, r) == pytest.approx(1000.0 + j_w / r**2)


# --- power management: the rules, called as the strategy calls them ----------------------------
#
# A rule takes the wheels' speed and the torque asked of them in a gear of overall ratio N and
# returns (engine wanted, engine required, machine torque N·m); the strategy (ima_hybrid.strategy_of)
# adds the minimum on and off times and the SOC floor, and the crank fills the rest with the engine.

def crank_curves(maps, speed_rad_s: float) -> tuple[float, float]:
    """(engine full load, machine's largest torque), N·m, at this crank speed (up to the engine's
    governed speed), read off the tables by linear interpolation."""
    full_load = np.interp(speed_rad_s, maps.engine_speed_rad_s[KNOTS], maps.engine_full_load_nm)
    motor_max = np.interp(speed_rad_s, maps.motor_limit_speed_rad_s[KNOTS], maps.motor_max_torque_nm)
    return float(full_load), float(motor_max)


def wheel_speed_at_least(speed_mps: float, radius_m: float) -> float:
    """The smallest wheel speed, rad/s, at which ω·r ≥ ``speed_mps`` in floating point."""
    w = speed_mps / radius_m
    while w * radius_m >= speed_mps:
        w = np.nextafter(w, 0.0)
    while w * radius_m < speed_mps:
        w = np.nextafter(w, np.inf)
    return float(w)


def wheel_torque_for(driveline_nm: float, ratio: float) -> float:
    """A wheel torque T_w whose T_w/N is exactly ``driveline_nm``, however the division is done."""
    t = driveline_nm * ratio
    for _ in range(64):
        if t / ratio == driveline_nm and t * (1.0 / ratio) == driveline_nm:
            return t
        t = np.nextafter(t, np.inf if t / ratio < driveline_nm else -np.inf)
    raise AssertionError(f"no wheel torque gives exactly {driveline_nm} N·m through {ratio}")


def cells() -> np.ndarray:
    return np.zeros(ima_hybrid.CELLS, dtype=np.int64)


# --- the thesis's rules (its §4.3, eqs. 1–3) ----------------------------------------------------

PT_ = THESIS.parameters
R_T = PT_[P.WHEEL_RADIUS_M]
# Assist at 300 rad/s in third: T_max = 84.66 N·m, T_m,max = 33.53 N·m. PT = 0.55 asks
# P_des = 0.55·(50 + 10) kW = 33 kW; T_max·ω = 25.40 kW, so P_mg = 7.60 kW and T_m = 25.3 N·m.
W_ASSIST = 300.0
# Regen at 10 m/s in third (crank 128 rad/s, T_m,max = 46.5 N·m), PB = 0.4.
V_REGEN = 10.0


def thesis(p: np.ndarray = PT_, *, crank_rad_s: float | None = None, speed_mps: float | None = None,
           wheel_rad_s: float | None = None, throttle: float = 0.0, brake: float = 0.0, gear: int = 2,
           wheel_torque_nm: float | None = None):
    """The thesis's rule at a crank speed (or a car speed, or a wheel speed) in ``gear``, asked for
    the wheel torque that the pedal positions PT, PB stand for: T_w = PT·N·(T_max + T_m,max), or
    −PB·r·M·g."""
    ratio = THESIS.maps.overall_ratios[gear]
    if wheel_rad_s is not None:
        wheel = wheel_rad_s
    else:
        wheel = crank_rad_s / ratio if crank_rad_s is not None else speed_mps / R_T
    if wheel_torque_nm is None:
        full_load, motor_max = crank_curves(THESIS.maps, max(wheel * ratio, p[P.ENGINE_LAUNCH_SPEED_RAD_S]))
        wheel_torque_nm = (throttle * ratio * (full_load + motor_max) if throttle > 0.0
                           else -brake * R_T * p[P.MASS_KG] * p[P.GRAVITY_M_S2])
    state = ima_hybrid.initial_state(p, wheel * R_T)
    return thesis_rules(p, THESIS.maps, wheel, wheel_torque_nm, gear, ratio, state, cells())[:3]


def test_thesis_assist_torque_is_p_mg_over_omega_capped_at_t_max() -> None:
    """T_m = min(P_mg/ω, T_m,max), P_mg = PT·(P_e + P_m) − T_max·ω; the engine wanted."""
    full_load, motor_max = crank_curves(THESIS.maps, W_ASSIST)
    wanted, must, t_m = thesis(crank_rad_s=W_ASSIST, throttle=0.55)
    assert wanted and not must
    assert t_m == pytest.approx((0.55 * 60_000.0 - full_load * W_ASSIST) / W_ASSIST, rel=1e-9)
    assert 0.0 < t_m < motor_max
    _, _, t_m = thesis(crank_rad_s=W_ASSIST, throttle=0.9)  # P_mg = 28.6 kW → 95 N·m → capped
    assert t_m == pytest.approx(motor_max, rel=1e-12)


def with_(p: np.ndarray, **slots: float) -> np.ndarray:
    changed = p.copy()
    for name, value in slots.items():
        changed[P[name.upper()]] = value
    return changed


@pytest.mark.parametrize("change", [
    dict(p=with_(PT_, engine_rated_power_w=30_000.0)),   # P_des = 22 kW < T_max·ω = 25.4 kW: P_mg < 0
    dict(throttle=0.5 * (1.0 - 1e-12)),                  # PT not above 0.5 (P_mg = 4.6 kW still > 0)
    dict(gear=0),                                        # first gear (gear index 0 = thesis gear 1)
], ids=["p_mg<0", "pt=0.5", "gear1"])
def test_thesis_assist_needs_every_condition(change: dict) -> None:
    """Each assist condition failing alone leaves the motor at 0."""
    base = dict(crank_rad_s=W_ASSIST, throttle=0.55)
    assert thesis(**base)[2] > 0.0
    assert thesis(**dict(base, **change))[2] == 0.0


def test_thesis_assist_just_above_half_throttle() -> None:
    assert thesis(crank_rad_s=W_ASSIST, throttle=0.5 * (1.0 + 1e-12))[2] > 0.0


def test_thesis_regen_torque_is_minus_pb_times_t_max() -> None:
    """T_m = −PB·T_m,max = −0.4·46.5 N·m."""
    assert thesis(speed_mps=V_REGEN, brake=0.4)[2] == pytest.approx(-0.4 * 46.5, rel=1e-12)


@pytest.mark.parametrize("change", [
    dict(speed_mps=20.0, gear=0),                       # crank at 808 rad/s, above the governed speed:
                                                        # no full load, P_mg = 0, not < 0
    dict(throttle=0.1),                                 # PT ≠ 0 (a traction request)
    dict(wheel_rad_s=np.nextafter(wheel_speed_at_least(16.0 * MPS_PER_KMH, R_T), 0.0)),  # v not > 16 km/h
    dict(speed_mps=3.0),
    dict(brake=0.05 * (1.0 - 1e-12)),                   # PB not > 0.05
], ids=["p_mg=0", "pt>0", "v=16kmh", "v<16kmh", "pb=0.05"])
def test_thesis_regen_needs_every_condition(change: dict) -> None:
    """Each regen condition failing alone leaves the motor at 0."""
    base = dict(speed_mps=V_REGEN, brake=0.4)
    assert thesis(**base)[2] < 0.0
    if "wheel_rad_s" in change:
        del base["speed_mps"]
    assert thesis(**dict(base, **change))[2] == 0.0


def test_thesis_regen_just_above_16_kmh() -> None:
    """v > 16 km/h is strict: the first speed above it regenerates, the one at it does not."""
    w = wheel_speed_at_least(16.0 * MPS_PER_KMH, R_T)
    if w * R_T == 16.0 * MPS_PER_KMH:
        assert thesis(wheel_rad_s=w, brake=0.4)[2] == 0.0
        w = np.nextafter(w, np.inf)
    assert thesis(wheel_rad_s=w, brake=0.4)[2] < 0.0


@pytest.mark.parametrize("speed, torque, wanted", [
    (0.0, 0.0, False),         # at rest, nothing asked: the engine stops
    (0.0, 100.0, True),        # a launch asked
    (V_REGEN, -200.0, True),   # braking, the crank above idle: it turns with the wheels (fuel cut)
    (2.0, -200.0, False),      # braking below idle speed: it would only idle
], ids=["parked", "launch", "braking-above-idle", "braking-below-idle"])
def test_thesis_engine_runs_while_asked_to_drive_or_turning_above_idle(speed, torque, wanted) -> None:
    assert thesis(speed_mps=speed, wheel_torque_nm=torque)[0] is wanted


# --- Honda IMA as ADVISOR fitted it (PTC_INSIGHT) ---------------------------------------------

PH = INSIGHT.parameters
R_I = PH[P.WHEEL_RADIUS_M]
T_MMAX = 46.5  # mc_max_trq below 2000 rpm
N_I = INSIGHT.maps.overall_ratios


def ima(p: np.ndarray = PH, *, driveline_nm: float, speed_mps: float = 10.0, gear: int = 2, soc: float = 0.7,
        warm: bool = True, exact: bool = False, wheel_rad_s: float | None = None, short: bool = False):
    """Honda's rule asked for the crankshaft torque T_dl = T_w/N at ``speed_mps`` (or
    ``wheel_rad_s``) in ``gear`` (third: at 10 m/s the crank turns at 128 rad/s, where
    T_m,max = 46.5 N·m); ``exact``: T_dl to the last bit (a threshold). (engine wanted, engine
    required, machine torque), or with ``short`` the machine torque where the engine cannot
    give the rest."""
    wheel = speed_mps / R_I if wheel_rad_s is None else wheel_rad_s
    speed_mps = wheel * R_I
    state = ima_hybrid.initial_state(p, speed_mps)
    state[S.SOC] = soc
    state[S.ENGINE_TEMPERATURE_C] = p[P.THERMOSTAT_C] if warm else p[P.AMBIENT_C]
    torque = wheel_torque_for(driveline_nm, N_I[gear]) if exact else driveline_nm * N_I[gear]
    rule = honda_ima(p, INSIGHT.maps, wheel, torque, gear, N_I[gear], state, cells())
    return rule[3] if short else rule[:3]


T_EMAX = 78.72  # the engine's full-load torque at 128 rad/s (10 m/s in third), FC_INSIGHT


@pytest.mark.parametrize("driveline, assist", [
    (25.0, 0.0),                       # threshold is strict: "above 25 N·m"
    (25.5, 0.129 * T_MMAX),            # T_dl/11 = 2.3 → raised to the 12.9 % floor
    (75.0, 75.0 / 11.0),               # inside the band: T_dl/11
    (78.7, 78.7 / 11.0),               # the most the engine gives alone: still partial assist
    (79.0, T_MMAX),                    # beyond the engine's full load: the machine's all
    (300.0, T_MMAX),
])
def test_honda_assist_is_one_eleventh_clipped_then_full(driveline: float, assist: float) -> None:
    """PTC_INSIGHT: T_m = T_dl/11 within [0.129, 0.32]·T_m,max above 25 N·m (the engine gives the
    rest); Honda's owner's manual: full assist under heavy acceleration, where the engine alone
    cannot give T_dl."""
    wanted, must, t_m = ima(driveline_nm=driveline, exact=driveline == 25.0)
    assert wanted and not must
    assert t_m == pytest.approx(assist, rel=1e-5)  # slope in the file: 0.090909 ≈ 1/11


def steady_wheel_torque(speed_mps: float, acceleration_mps2: float = 0.0) -> float:
    """T_w = r·(f_r·M·g + (T₀ + k·M)/r + ½ρC_dA·v² + M·a), N·m: the flat road's steady load, its
    axle loss included, plus M·a, from the vehicle file's chassis, written out here apart from the
    model's ``vehicle`` functions."""
    c = INSIGHT.spec.chassis
    force = (c.rolling_resistance_coefficient * c.mass_kg * c.gravity_m_s2
             + (c.axle_loss_torque_nm + c.axle_loss_torque_per_kg_nm * c.mass_kg) / c.wheel_radius_m
             + 0.5 * c.air_density_kg_m3 * c.drag_coefficient * c.frontal_area_m2 * speed_mps ** 2
             + c.mass_kg * acceleration_mps2)
    return c.wheel_radius_m * force


@pytest.mark.parametrize("acceleration", [0.0, 0.1, 0.25, -0.5])
def test_acceleration_asked_is_the_force_beyond_the_steady_load_per_kg(acceleration: float) -> None:
    torque = steady_wheel_torque(25.0, acceleration)
    assert ima_hybrid.acceleration_asked(PH, 25.0, torque) == pytest.approx(acceleration, abs=1e-12)


@pytest.mark.parametrize("acceleration, assists", [(0.0, False), (0.09, False), (0.11, True), (0.3, True)])
def test_honda_light_assist_only_while_accelerating(acceleration: float, assists: bool) -> None:
    """At a steady 90 km/h in fifth the crank is asked for more than the 25 N·m threshold, yet the
    engine drives alone (ADVISOR's account of the test data: the machine assists "when
    accelerating"; Honda: the engine alone at cruise); asked for more than 0.1 m/s² beyond the
    steady load, the machine assists."""
    speed, fifth = 25.0, 4
    torque = steady_wheel_torque(speed, acceleration)
    assert torque / N_I[fifth] > PH[P.ASSIST_TORQUE_THRESHOLD_NM]
    state = ima_hybrid.initial_state(PH, speed)
    state[S.SOC] = 0.7  # above the charge rule's threshold: neither assist nor charge at cruise
    t_m = honda_ima(PH, INSIGHT.maps, speed / R_I, torque, fifth, N_I[fifth], state, cells())[2]
    assert (t_m > 0.0) == assists and t_m >= 0.0


def test_honda_engine_alone_at_a_steady_90_kmh_assists_on_a_grade() -> None:
    """Driven: five minutes at 90 km/h in fifth on the flat, no assist; the same up a 3 % grade
    (the load of 0.29 m/s² of acceleration), assist on every step."""
    time = np.arange(0.0, 301.0)
    speed = np.minimum(time / 25.0, 1.0) * 25.0
    for grade, assist in ((0.0, False), (0.03, True)):
        cycle = hevsim.DriveCycle("steady_90", time, speed, np.full(time.size, grade))
        trace = hevsim.simulate(INSIGHT, cycle).trace
        cruise = trace[trace.time_s > 120.0]
        assert (cruise.gear == 5).all()
        assert ((cruise["mode"] == "assist") == assist).all()


def climate(tmp_path, mode: str, belt_w: float = 0.0) -> hevsim.Summary:
    """insight2000 on UDDS with its climate control in ``mode`` and ``belt_w`` on its belt."""
    raw = edit(edit(spec("insight2000"), "control.climate_control", mode), "accessory.mechanical_load_w", belt_w)
    return hevsim.simulate(write_vehicle(tmp_path, raw, f"{mode}_{belt_w:g}.json"), "udds", trace=False).summary


def test_climate_control_in_auto_keeps_the_engine_running(tmp_path) -> None:
    """insightcentral.net, "Climate Control System": in full-auto mode idle stop does not take
    place while the system wishes to run the A/C compressor; in "Econ" mode it does."""
    off, econ, auto = (climate(tmp_path, mode) for mode in ("off", "econ", "auto"))
    assert econ.fuel_g == off.fuel_g and econ.time_in_mode_s["idle_stop"] == off.time_in_mode_s["idle_stop"] > 0.0
    assert auto.time_in_mode_s["idle_stop"] == auto.time_in_mode_s["engine_off"] == 0.0
    assert auto.behaviour.engine_starts == 0 and auto.fuel_g > off.fuel_g


def test_a_belt_load_is_carried_by_the_engine_and_balanced(tmp_path) -> None:
    """1.5 kW on the belt while the engine turns: it burns at least that much more fuel energy
    (no engine is better than lossless), and the balance closes with the load among the sinks."""
    without, loaded = climate(tmp_path, "econ"), climate(tmp_path, "econ", 1500.0)
    engine_on_s = sum(loaded.time_in_mode_s[m] for m in ima_hybrid.DECLARATION.engine_on_modes)
    lhv = PH[P.FUEL_LHV_J_PER_G]
    assert (loaded.fuel_g - without.fuel_g) * lhv >= 1500.0 * engine_on_s
    assert abs(loaded.energy_balance_residual_j) <= 1e-9 * loaded.energy_throughput_j


def test_full_assist_is_never_in_first_gear() -> None:
    assert ima(driveline_nm=300.0, gear=0)[2] == 0.0


@pytest.mark.parametrize("gear, soc, most", [
    (2, 0.7, T_MMAX),   # short of the torque asked: the machine's all (a step in which T_dl is a
    (1, 0.5, T_MMAX),   # little below T_e,max, the gearbox's loss and the crank's inertia on top)
    (0, 0.7, 0.0),      # never in first gear,
    (0, 0.5, 0.0),      # where the charge is dropped instead
])
def test_honda_gives_full_assist_where_the_engine_falls_short(gear: int, soc: float, most: float) -> None:
    assert ima(driveline_nm=70.0, gear=gear, soc=soc, short=True) == most
    assert ima(driveline_nm=-40.0, gear=gear, soc=soc, short=True) == ima(driveline_nm=-40.0, gear=gear, soc=soc)[2]


def test_honda_no_assist_in_first_gear() -> None:
    """Gear index 0: the engine carries the whole driveline torque."""
    wanted, _, t_m = ima(gear=0, driveline_nm=60.0)
    assert wanted and t_m == 0.0


@pytest.mark.parametrize("driveline, regen", [(-14.9, 0.0), (-15.0, 0.0), (-20.0, -14.0), (-100.0, -T_MMAX)])
def test_honda_regen_below_minus_15_nm(driveline: float, regen: float) -> None:
    """T_m = −0.7·|T_dl| below −15 N·m, up to the generator's maximum."""
    wanted, _, t_m = ima(driveline_nm=driveline, exact=driveline == -15.0)
    assert wanted and t_m == pytest.approx(regen, rel=1e-12)


def test_honda_regen_only_from_10_mph() -> None:
    """No regen below 10 mph = 4.4704 m/s. (The shipped engine-off rule, decelerating below 4.5 m/s,
    stops the engine there, so it is disabled here to isolate the regen rule.)"""
    p = with_(PH, engine_off_below_speed_mps=0.0)
    w = wheel_speed_at_least(10.0 * MPS_PER_MPH, R_I)
    assert ima(p, driveline_nm=-40.0, wheel_rad_s=w)[2] == pytest.approx(-28.0, rel=1e-12)
    assert ima(p, driveline_nm=-40.0, wheel_rad_s=np.nextafter(w, 0.0))[2] == 0.0


@pytest.mark.parametrize("change, on, must", [
    (dict(driveline_nm=-20.0, speed_mps=4.4, gear=0), False, False),   # decelerating below 4.5 m/s
    (dict(driveline_nm=-20.0, speed_mps=4.6, gear=0), True, False),    # decelerating above it
    (dict(driveline_nm=10.0, speed_mps=4.4, gear=0), True, False),     # accelerating below it
    (dict(driveline_nm=-20.0, speed_mps=4.4, gear=0, warm=False), False, True),  # cold: it must run
    (dict(driveline_nm=-20.0, speed_mps=4.6, gear=2), False, False),   # above 4.5 m/s, but it would only idle
    (dict(driveline_nm=-20.0, speed_mps=4.6, gear=2, soc=0.2), True, False),  # ... unless at the SOC floor
    (dict(driveline_nm=0.0, speed_mps=0.0, gear=0), False, False),     # stopped: idle stop
], ids=["decel-below", "decel-above", "accel-below", "cold", "would-idle", "would-idle-soc-low", "stopped"])
def test_honda_engine_off_when_decelerating_below_4_5_mps(change: dict, on: bool, must: bool) -> None:
    """PTC_INSIGHT: the engine stops with the car and when decelerating below 4.5 m/s, once warm
    (85 % of its thermostat's temperature); a cold engine must run."""
    assert ima(**change)[:2] == (on, must)


def test_honda_strategy_runs_the_engine_at_the_soc_floor() -> None:
    """The strategy over Honda's rule: decelerating below 4.5 m/s the engine stops (and the machine
    on its crank with it), but at the SOC floor it runs and the machine generates at least the
    accessories' 200 W."""
    strategy = ima_hybrid.strategy_of(honda_ima)
    speed = 4.4
    engine_on, machine_nm, mode = {}, {}, {}
    for soc in (0.7, PH[P.SOC_LOW]):
        state = ima_hybrid.initial_state(PH, speed)
        state[S.SOC] = soc
        state[S.TIME_SINCE_SWITCH_S] = 10.0  # on long enough to be let stop
        u, point = np.zeros(len(U)), np.zeros(len(ima_hybrid.Pt))
        strategy(PH, INSIGHT.maps, speed / R_I, -20.0 * N_I[0], state, 0.1, u, point, cells())
        engine_on[soc], machine_nm[soc] = u[U.ENGINE_ON], u[U.MOTOR_TORQUE_NM]
        mode[soc] = ima_hybrid.DECLARATION.modes[int(point[ima_hybrid.Pt.MODE])]
        if soc == 0.7:
            assert point[ima_hybrid.Pt.MOTOR_TORQUE_NM] == 0.0 and point[ima_hybrid.Pt.ENGINE_SPEED_END_RAD_S] == 0.0
    assert engine_on == {0.7: 0.0, PH[P.SOC_LOW]: 1.0}
    assert mode[0.7] == "engine_off"
    crank_speed = speed / R_I * N_I[0]
    assert -machine_nm[PH[P.SOC_LOW]] * crank_speed > PH[P.ACCESSORY_ELECTRICAL_W]


@pytest.mark.parametrize("soc, charge", [(0.5, -0.32 * T_MMAX), (0.55, -10.0), (0.6, 0.0), (0.7, 0.0)])
def test_honda_charges_below_charge_below_soc(soc: float, charge: float) -> None:
    """Below charge_below_soc (0.6) the generator loads the engine with 200 N·m per unit SOC deficit,
    capped at 32 % of T_m,max (and at what the engine has to spare)."""
    wanted, _, t_m = ima(driveline_nm=10.0, soc=soc)
    assert wanted and t_m == pytest.approx(charge, abs=1e-9)


def test_honda_charges_only_with_torque_to_spare() -> None:
    """At the governed speed the engine has no full load left: nothing to charge with."""
    speed = 1.01 * PH[P.ENGINE_MAX_SPEED_RAD_S] / N_I[4] * R_I  # fifth gear, just above 6000 rpm
    assert ima(driveline_nm=0.0, soc=0.5, gear=4, speed_mps=speed)[2] == 0.0
    assert ima(driveline_nm=0.0, soc=0.5, gear=4, speed_mps=0.9 * speed)[2] < 0.0


def test_cranking_drag_is_the_closed_throttle_torque_over_the_run_up_angle():
    """Cranked from rest at a constant rev rate, the engine's drag |T_ct|·ω integrated over the
    run-up (here numerically, 100,000 steps) is |T_ct|·ω²/(2·ω̇)."""
    closed_nm, speed, rate = -12.5, 94.0, 400.0
    t = np.linspace(0.0, speed / rate, 100_001)
    power = -closed_nm * rate * t  # |T_ct|·ω(t), W
    integrated = float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(t)))
    assert engine.cranking_drag_j(closed_nm, speed, rate) == pytest.approx(integrated, rel=1e-9)
