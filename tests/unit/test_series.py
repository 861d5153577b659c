"""The series hybrid (powertrains/series.py) and its shipped vehicle advisor_small_series: the
engine's best-efficiency line against ADVISOR's, the thermostat's and the power follower's rules,
the SOC window at both edges, the price of a start, bad input, and the physical bound on its
charge-sustaining fuel.

advisor_small_series is ADVISOR's default series hybrid, a hypothetical car: ADVISOR publishes no
fuel figure for it and none exists for a real car, so it is validated against physics only.
"""

from __future__ import annotations

import numpy as np
import pytest

import hevsim
from hevsim.components import battery
from hevsim.components.engine import best_efficiency_line, fuel_rate
from hevsim.errors import InputError
from hevsim.procedures import single_cycle
from hevsim.vehicles import load_vehicle

from ..helpers import DELETE, edit, spec, write_vehicle

NAME = "advisor_small_series"
# ADVISOR PTC_SER.m's genset locus for SERIES_defaults_in (run in Octave 7.3, gc_trq_scale 0.51157):
# cs_pwr, W, and cs_spd, rad/s, searched over integer rad/s on its g/kWh map resampled to 11 × 11.
# Its first point is not searched (the file's loop starts at the second).
ADVISOR_POWER_W = (4740.243, 8769.886, 12799.529, 16829.172, 20858.815, 24888.458, 28918.101, 32947.744,
                   36977.387, 41007.03)
ADVISOR_SPEED_RAD_S = (107.0, 154.0, 248.0, 326.0, 351.0, 374.0, 424.0, 487.0, 498.0, 596.9)
PEAK_ENGINE_EFFICIENCY = 0.3409  # FC_SI41_emis: 247.9 g/kWh at 42.6 kJ/g, the map's best node
GENERATOR_EFFICIENCY = 0.95      # GC_ETA95
RUN_UP_S = 104.5 / 500.0         # the engine's cranking speed at its rev rate (FC_SI41_emis; the crank drivetrain's)
MIN_VOLTAGE_V = 237.5            # ESS_PB25 ess_min_volts 9.5 V × 25 modules


def power_follower(tmp_path, **control) -> hevsim.Vehicle:
    """advisor_small_series with a power-following genset (hevsim's parameters for the test)."""
    raw = spec(NAME)
    raw["control"] = {"strategy": "power_follower", "soc_low": 0.4, "soc_high": 0.8, "genset_min_power_w": 5000.0,
                      "genset_max_power_w": 41000.0, "charge_power_w": 100_000.0, "engine_min_on_s": 2.0,
                      "engine_min_off_s": 1.0, **control}
    return load_vehicle(write_vehicle(tmp_path, raw))


def fuel_g_s(maps, speed: float, power: float) -> float:
    return fuel_rate(speed, power / speed, maps.fuel_speed_rad_s, maps.fuel_torque_nm, maps.fuel_rate_g_s, (0, 0))[0]


def test_best_efficiency_line_is_no_worse_than_advisors() -> None:
    """On ADVISOR's own powers, the line's speed burns no more than ADVISOR's locus speed on the same
    map (hevsim searches 1001 speeds on the map itself; ADVISOR integer speeds on a resampled map),
    and within 3 % of it: the two searches find the same valley."""
    maps = load_vehicle(NAME).maps
    powers, speeds = best_efficiency_line(maps.fuel_speed_rad_s, maps.fuel_torque_nm, maps.fuel_rate_g_s,
                                          maps.engine_speed_rad_s, maps.engine_full_load_nm, 596.9, points=11)
    np.testing.assert_allclose(powers[1:], ADVISOR_POWER_W, rtol=1e-6)
    for power, ours, theirs in zip(powers[1:], speeds[1:], ADVISOR_SPEED_RAD_S, strict=True):
        assert fuel_g_s(maps, ours, power) <= fuel_g_s(maps, theirs, power) * (1.0 + 1e-12)
        assert fuel_g_s(maps, ours, power) == pytest.approx(fuel_g_s(maps, theirs, power), rel=0.03)


def test_line_stays_within_the_full_load_curve() -> None:
    maps = load_vehicle(NAME).maps
    full_load = np.interp(maps.line_speed_rad_s, maps.engine_speed_rad_s[0], maps.engine_full_load_nm)
    assert np.all(maps.line_power_w[0] / maps.line_speed_rad_s <= full_load * (1.0 + 1e-12))


def genset_on(trace) -> np.ndarray:
    return trace["mode"].astype(str).str.startswith("genset").to_numpy()


def test_thermostat_starts_at_soc_low_and_runs_at_its_one_power() -> None:
    """PTC_SER: the engine comes on once the SOC reaches 0.4 and then gives 20 503.5 W (half its
    peak), more only where the battery cannot give the rest (its terminals at their 237.5 V
    floor), at the floor more if the bus asks more, unless the battery cannot take the surplus (a
    named limit)."""
    trace = hevsim.simulate(NAME, "us06", 0.1, soc_initial=0.42).trace
    on = genset_on(trace)
    soc = trace.soc.to_numpy()
    assert not on[soc > 0.4 + 1e-3][:10].any()  # off until the floor of the thermostat
    assert on[np.flatnonzero(soc <= 0.4)].all()
    shaft = (trace.engine_torque_nm * trace.engine_speed_rad_s).to_numpy()
    free = on & (trace.limit.astype(str).to_numpy() == "none")
    above = free & (soc > 0.4)
    more = shaft > 20503.515 * (1.0 + 1e-9)
    assert (above & ~more).sum() > 100
    np.testing.assert_allclose(shaft[above & ~more], 20503.515, rtol=1e-9)
    np.testing.assert_allclose(trace.battery_voltage_v.to_numpy()[above & more], MIN_VOLTAGE_V, rtol=1e-6)
    # at the floor (cs_max_pwr "exceeded only if SOC < cs_lo_soc") it carries the bus if that asks more
    assert np.all(shaft[free & (soc <= 0.4)] >= 20503.515 * (1.0 - 1e-9))


def climb(speed_mps: float, grade: float, duration_s: float) -> hevsim.DriveCycle:
    """Up to ``speed_mps`` in 20 s, held on a steady ``grade``, and down to rest in the last 30 s."""
    t = np.arange(0.0, duration_s)
    v = np.minimum(t / 20.0, 1.0) * speed_mps
    v[-30:] = np.linspace(speed_mps, 0.0, 30)
    return hevsim.DriveCycle(f"climb_{grade:g}", t, v, grade=np.full(t.shape, grade))


@pytest.mark.parametrize("vehicle, cycle, soc_initial, top_key, top_w", [
    ("volt2016", climb(33.0, 0.10, 1200.0), 0.18, "control.genset_min_power_w", 75_000.0),
    (NAME, climb(25.0, 0.06, 1800.0), 0.45, "control.genset_power_w", ADVISOR_POWER_W[-1])])
def test_a_car_falls_behind_with_its_genset_on_only_at_the_gensets_top(vehicle, cycle, soc_initial, top_key,
                                                                       top_w) -> None:
    """Up a long grade, the genset carries what the battery cannot, up to its top (volt2016: 75 kW,
    its engine's and generator's; advisor_small_series: 41.0 kW, the top of PTC_SER's locus): the
    car runs behind the trace with the genset on only at that top, and drives at least as far as
    the same car whose genset gives its top whenever it runs. Sized from the point the battery at
    its floor could carry, volt2016's genset had run at 7.5 kW and the car had crawled (3.0 m/s at
    600 s, 6.4 of 38.8 km), advisor_small_series's at 20.5 kW (15.5 m/s, 33.8 of 44.4 km). Short
    of the bus's limits (the battery's power or SOC), not the machine's own curve."""
    run = hevsim.simulate(vehicle, cycle, soc_initial=soc_initial)
    trace = run.trace
    short = genset_on(trace) & np.isin(trace.limit.astype(str).to_numpy(), ("battery_power", "soc_low"))
    assert short.any()
    np.testing.assert_allclose(trace.u_engine_power_watts.to_numpy()[short], top_w, rtol=1e-9)
    at_top = hevsim.simulate(hevsim.variant(vehicle, {top_key: [top_w]}, 0), cycle, soc_initial=soc_initial,
                             trace=False).summary
    assert run.summary.distance_m >= at_top.distance_m * (1.0 - 1e-9)


def genset_time_s(summary: hevsim.Summary) -> float:
    return sum(time_s for mode, time_s in summary.time_in_mode_s.items() if mode.startswith("genset"))


def test_the_thermostat_starts_where_the_soc_reaches_soc_low_whatever_the_step() -> None:
    """On HWFET the SOC reaches 0.40 within the 1 s step at 668 s, where the piece before had drawn
    less than this one: predicted from that piece's rate no crossing, the engine started at 669 s,
    97.01 s of running at 0.01 s became 96.0 (1.04 % less fuel). Cut where the piece's own rate
    takes the SOC there, it runs as long at any step, to a tenth of a second (the SOC it reaches
    668 s with moves with the step by 2e-5, 0.05 s of its drain)."""
    fine = genset_time_s(hevsim.simulate(NAME, "hwfet", 0.01, trace=False).summary)
    for dt in (1.0, 0.5):
        assert genset_time_s(hevsim.simulate(NAME, "hwfet", dt, trace=False).summary) == pytest.approx(fine, abs=0.1)


def test_thermostat_stops_at_soc_high() -> None:
    """From the floor, on HWFET repeated, the genset charges; above soc_high it is never on but
    for its minimum on time."""
    trace = hevsim.simulate(NAME, "hwfet", 0.1, soc_initial=0.79).trace
    on, soc = genset_on(trace), trace.soc.to_numpy()
    assert not on[soc >= 0.8].any()


def test_each_start_costs_its_cranking_energy() -> None:
    """E = (½·J·ω² + |T_ct(ω)|·ω²/(2·rev rate))/η_gen at ω = 104.5 rad/s, J = 0.11 kg·m²,
    T_ct = −9.398967 N·m (FC_SI41_emis), rev rate 500 rad/s², η 0.95: 740.3 J a start."""
    expected = (0.5 * 0.11 * 104.5**2 + 9.398967431 * 104.5**2 / 1000.0) / 0.95
    dt = 0.1
    trace = hevsim.simulate(NAME, "us06", dt, soc_initial=0.42).trace
    on = genset_on(trace)
    starts = int(np.sum(on[1:] & ~on[:-1]) + on[0])
    assert starts >= 1
    assert float(np.sum(trace.cranking_loss_w.to_numpy()) * dt) == pytest.approx(starts * expected, rel=1e-9)


def pack_state(soc: float) -> tuple[float, float, float]:
    """(Voc V, R discharging Ω, R charging Ω) of the shipped pack at this SOC, from its tables."""
    maps = load_vehicle(NAME).maps
    return tuple(float(np.interp(soc, maps.battery_soc[0], table)) for table in (
        maps.battery_open_circuit_v, maps.battery_discharge_resistance_ohm, maps.battery_charge_resistance_ohm))


@pytest.mark.parametrize("dt", [0.01, 0.1, 1.0])
def test_a_start_draws_over_its_run_up_whatever_the_step(dt: float) -> None:
    """A start's energy E (740.3 J) is drawn over the engine's run-up, t = 104.5/500 s
    (``battery.event_draw``): at I = E/(t·Voc), whose I²R loss E·R·I/Voc (14.03 J from SOC 0.39)
    does not depend on the step, and the pack stays above its 237.5 V floor through it. Started at
    rest below soc_low, the first step is the start: its battery loss less the bus's own
    (Voc·I_stored − P, I from P = Voc·I − R·I²) is the start's. Priced within the step, on US06
    from SOC 0.42 at 0.01 s a start had taken the pack to 134.8 V drawing 54.5 kW, past its
    matched load Voc²/4R = 48.7 kW, and lost 545 J."""
    first = hevsim.simulate(NAME, "us06", dt, soc_initial=0.39).trace.iloc[0]
    assert first.engine_running == 0.0 and first.cranking_loss_w * dt == pytest.approx(740.266, rel=1e-5)
    voc, r_discharge, r_charge = pack_state(first.soc)
    bus_w = first.battery_terminal_w - first.cranking_loss_w
    r_bus = r_discharge if bus_w > 0.0 else r_charge
    bus_a = battery.current(bus_w, voc, r_bus)
    bus_loss_w = voc * battery.stored(bus_a, 0.9) - bus_w  # ESS_PB25 ess_coulombic_eff 0.9
    energy_j = first.cranking_loss_w * dt
    start_a = energy_j / RUN_UP_S / voc
    assert (first.battery_loss_w - bus_loss_w) * dt == pytest.approx(energy_j * r_discharge * start_a / voc, rel=1e-9)
    assert first.battery_voltage_v == pytest.approx(voc - r_bus * bus_a - r_discharge * start_a, rel=1e-12)
    trace = hevsim.simulate(NAME, "us06", dt, soc_initial=0.42).trace
    assert genset_on(trace).any() and trace.battery_voltage_v.min() >= MIN_VOLTAGE_V * (1.0 - 1e-12)


@pytest.mark.parametrize("soc_initial, cycle, edge", [(0.2, "us06", "soc_min"), (0.95, "nycc", "soc_max"),
                                                      (0.2, "wvu_5peak", "soc_min")])
def test_soc_never_leaves_the_window_from_its_edge(soc_initial: float, cycle: str, edge: str) -> None:
    """Started at an edge of the battery's window (0.2–0.95), the SOC never crosses it: the battery's
    power over a piece is held to what brings it to the edge."""
    s = hevsim.simulate(NAME, cycle, 0.1, soc_initial=soc_initial, trace=False).summary
    assert 0.2 - 1e-9 <= s.soc_min and s.soc_max <= 0.95 + 1e-9
    assert (s.soc_max if edge == "soc_max" else s.soc_min) == pytest.approx(soc_initial, abs=1e-9)


def test_power_follower_follows_the_demand(tmp_path) -> None:
    """Engine power = bus demand/η_gen + c·(0.6 − SOC) between 5 and 41 kW while on: on US06 it
    varies over most of that range, and the SOC stays in its window."""
    vehicle = power_follower(tmp_path)
    trace = hevsim.simulate(vehicle, "us06", 0.1, soc_initial=0.6).trace
    on = genset_on(trace)
    power = trace.u_engine_power_watts.to_numpy()[on]
    assert power.min() == pytest.approx(5000.0, rel=1e-9) and power.max() > 30_000.0
    assert 0.2 <= trace.soc.min() and trace.soc.max() <= 0.95


@pytest.mark.parametrize("strategy, cycle", [
    ("thermostat", "udds"), ("thermostat", "hwfet"), ("thermostat", "us06"),
    ("power_follower", "udds"), ("power_follower", "hwfet"), ("power_follower", "us06")])
def test_charge_sustaining_fuel_respects_the_physical_bound(tmp_path, strategy: str, cycle: str) -> None:
    """The strategy sustains the charge (SAE J1711: the cells' net energy within 1 % of the fuel
    energy), and the charge-balanced run's fuel at the engine's peak efficiency through the
    generator, plus its cells' net energy, covers at least what the wheels take less all they give
    back braking, plus the accessories: E_f·η_e,max·η_gen + E_cells ≥ E_wheel+ − E_brake + E_acc."""
    vehicle = power_follower(tmp_path) if strategy == "power_follower" else load_vehicle(NAME)
    test = single_cycle(vehicle, cycle, trace=False)
    assert test.correction.method == "charge_balanced"
    s = test.balanced[0].summary
    cells_j = s.energy_balance_j["battery_chemical_j"]
    assert abs(cells_j) <= 0.01 * s.fuel_energy_j
    supplied = s.fuel_energy_j * PEAK_ENGINE_EFFICIENCY * GENERATOR_EFFICIENCY + cells_j
    accessories_j = s.energy_balance_j["accessory_j"]  # from the battery and the genset both
    assert accessories_j == pytest.approx(700.0 * s.duration_s, rel=1e-9)  # ACC_HYBRID, all run long
    assert supplied >= s.wheel_energy_positive_j - s.wheel_energy_braking_j + accessories_j
    assert np.isfinite(test.mpg_us_soc_corrected) and test.mpg_us_soc_corrected > 0.0


# --- bad input ----------------------------------------------------------------------------------

@pytest.mark.parametrize("dotted, value, named", [
    ("generator", DELETE, "generator"),
    ("transmission", {"gear_ratios": [3.0]}, "transmission"),
    ("control.strategy", "ecms", "control"),
    ("control.soc_low", 0.1, "control.soc_low"),
    ("brakes.regen_share", [0.0, 0.5], "brakes"),
    ("reduction.efficiency", 0.97, "reduction"),
])
def test_bad_series_file_is_one_line_naming_the_key(tmp_path, dotted: str, value, named: str) -> None:
    path = write_vehicle(tmp_path, edit(spec(NAME), dotted, value))
    with pytest.raises(InputError) as caught:
        load_vehicle(path)
    message = str(caught.value)
    assert "\n" not in message and named in message, message


@pytest.mark.parametrize("vehicle", ["advisor_small_series", "volt2016"])
def test_a_rotors_own_spin_is_not_regeneration(vehicle: str) -> None:
    """With a mass factor's gear part on its rotor (0.1: J = 0.1·M·r²) the Volt had regenerated
    22.6 MJ on UDDS where its wheels gave up 3.07 MJ braking: the rotor's spin, which the battery
    had given it, was counted as braking's."""
    heavy_rotor = hevsim.variant(vehicle, {"chassis.mass_factor_per_ratio_squared": [0.1]}, 0)
    s = hevsim.simulate(heavy_rotor, "udds", trace=False).summary
    assert 0.0 < s.energy_regen_braking_j <= s.wheel_energy_braking_j


def test_an_empty_battery_does_not_carry_the_accessories_past_its_floor() -> None:
    """With 20 kW of accessories and the genset's 20.1 kW, the SOC had fallen to 0.197 below the
    floor of 0.2 on UDDS (and a 50-tonne car under ECMS to 0.19998, which ended its run with an
    error about an initial SOC no one had given): traction was cut to the window, the accessories
    not."""
    heavy_load = hevsim.variant(NAME, {"generator.max_power_w": [20099.0], "accessory.electrical_load_w": [20000.0],
                                       "machine.torque_scale": [5.05]}, 0)
    s = hevsim.simulate(heavy_load, "udds", trace=False).summary
    assert s.soc_min >= load_vehicle(NAME).spec.battery.soc_min - 1e-12
    assert abs(s.energy_balance_residual_j) <= 1e-9 * s.energy_throughput_j
