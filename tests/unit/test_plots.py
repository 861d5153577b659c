"""The run plot: a valid PNG from a real run, a clear error without a trace, and its integrals."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

import hevsim
from hevsim import plots
from hevsim.powertrains import TOPOLOGIES
from hevsim.components.interpolation import KNOTS, grid
from hevsim.plots import (brake_efficiency_map, cumulative, engine_on_map, machines_on_maps, panels_of,
                          plot_run, trace_dt)

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def nycc() -> tuple[hevsim.Result, hevsim.Vehicle]:
    vehicle = hevsim.load_vehicle("insight2000")
    return hevsim.simulate(vehicle, "nycc", 0.1), vehicle


def test_plot_run_writes_a_png(nycc, tmp_path) -> None:
    result, vehicle = nycc
    path = plot_run(result, vehicle, tmp_path / "nycc.png")
    assert path == tmp_path / "nycc.png"
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC
    assert len(data) > 50_000


def test_plot_run_accepts_a_string_path_and_a_title(nycc, tmp_path) -> None:
    result, vehicle = nycc
    path = plot_run(result, vehicle, str(tmp_path / "titled.png"), title="baseline")
    assert path.read_bytes()[:8] == PNG_MAGIC


def test_plot_run_leaves_pyplot_alone(nycc, tmp_path) -> None:
    import sys

    result, vehicle = nycc
    had_pyplot = "matplotlib.pyplot" in sys.modules
    plot_run(result, vehicle, tmp_path / "quiet.png")
    assert ("matplotlib.pyplot" in sys.modules) == had_pyplot


def test_plot_run_rejects_a_result_without_trace(nycc, tmp_path) -> None:
    result, vehicle = nycc
    without = dataclasses.replace(result, trace=None)
    with pytest.raises(ValueError, match="trace"):
        plot_run(without, vehicle, tmp_path / "none.png")
    assert not (tmp_path / "none.png").exists()


@pytest.mark.parametrize("name, expected", [
    ("insight2000", ["speed", "soc", "fuel", "battery", "mode"]),
    ("advisor_small_conventional", ["speed", "fuel", "mode"]),
    ("leaf2016", ["speed", "soc", "battery", "mode"]),
    ("advisor_small_series", ["speed", "soc", "fuel", "battery", "mode"])])
def test_only_the_panels_the_powertrain_has(name: str, expected: list[str]) -> None:
    """No empty SOC and battery panels for a car without a traction battery, no fuel for a BEV."""
    vehicle = hevsim.load_vehicle(name)
    trace = hevsim.simulate(vehicle, "nycc", 1.0).trace
    names = [getattr(draw, "func", draw).__name__.removesuffix("_panel") for draw, _ in panels_of(trace, vehicle)]
    assert names == expected


def test_cumulative_fuel_and_time_step() -> None:
    trace = pd.DataFrame({"time_s": np.arange(5) * 0.5})
    assert trace_dt(trace, 1.0) == pytest.approx(0.5)
    assert trace_dt(trace.iloc[:1], 0.1) == 0.1
    np.testing.assert_allclose(cumulative(np.full(4, 2.0), 0.5), [1.0, 2.0, 3.0, 4.0])


def test_brake_efficiency_on_the_map_grid(nycc) -> None:
    _, vehicle = nycc
    maps, lhv = vehicle.maps, vehicle.spec.engine.fuel_lhv_j_per_g
    rpm, torque, eta = brake_efficiency_map(maps, lhv, subdivisions=1)
    i, j = 6, 5
    speed, torque = maps.fuel_speed_rad_s[KNOTS, i], maps.fuel_torque_nm[KNOTS, j]
    assert eta[i, j] == pytest.approx(100.0 * torque * speed / (maps.fuel_rate_g_s[i, j] * lhv))
    assert rpm[i, j] == pytest.approx(speed * 60.0 / (2.0 * np.pi))
    assert 20.0 < eta.max() < 45.0  # a petrol engine's peak brake efficiency


def test_brake_efficiency_is_masked_at_and_below_zero_torque_and_above_full_load() -> None:
    maps = SimpleNamespace(fuel_speed_rad_s=grid([100.0, 200.0]), fuel_torque_nm=grid([-10.0, 0.0, 50.0]),
                           fuel_rate_g_s=np.full((2, 3), 1.0), engine_speed_rad_s=grid([100.0, 200.0]),
                           engine_full_load_nm=np.array([50.0, 40.0]))
    _, _, eta = brake_efficiency_map(maps, 40_000.0, subdivisions=1)
    assert eta.mask[:, :2].all()
    assert eta[0, 2] == pytest.approx(100.0 * 50.0 * 100.0 / 40_000.0)
    assert eta.mask[1, 2]  # 50 N·m is above the 40 N·m full load at 200 rad/s


def test_no_fired_point_is_drawn_at_a_fuel_cut() -> None:
    """A step's fuel is its pieces' mean while its engine point is its longest piece's: a cut
    piece (at the closed-throttle torque) beside a fired one is not drawn as fired. At 1 s on
    NYCC every point drawn fired lies above the closed-throttle curve, and some steps with fuel
    are left out."""
    vehicle = hevsim.load_vehicle("insight2000")
    trace, maps = hevsim.simulate(vehicle, "nycc", 1.0).trace, vehicle.maps
    fired = plots.fired_points(trace, maps)
    closed = np.interp(trace["engine_speed_rad_s"], maps.engine_speed_rad_s[KNOTS], maps.engine_closed_throttle_nm)
    assert (trace["engine_torque_nm"].to_numpy()[fired] > closed[fired]).all()
    assert 0 < fired.sum() < (trace["fuel_rate_g_s"] > 0.0).sum()


@pytest.mark.parametrize("name, expected", [
    ("insight2000", ["motor"]), ("advisor_small_conventional", []), ("leaf2016", []),  # FASTSim's: a power curve
    ("advisor_small_series", ["machine"]), ("prius_jpn", ["motor", "generator"])])
def test_every_machine_with_a_map_is_shown_on_it(name: str, expected: list[str]) -> None:
    vehicle = hevsim.load_vehicle(name)
    assert machines_on_maps(hevsim.simulate(vehicle, "nycc", 1.0).trace, vehicle) == expected


@pytest.mark.parametrize("name, expected", [
    ("insight2000", True), ("advisor_small_conventional", True), ("advisor_small_series", True), ("prius_jpn", True),
    ("fusion2012", False), ("volt2016", False), ("leaf2016", False)])  # FASTSim's engines: efficiency against power
def test_an_engine_is_shown_on_its_fuel_map_only_if_it_has_one(name: str, expected: bool) -> None:
    vehicle = hevsim.load_vehicle(name)
    assert engine_on_map(hevsim.simulate(vehicle, "nycc", 1.0).trace, vehicle) == expected


@pytest.mark.parametrize(("name", "expected"), [("volt2016", "charge-sustaining band"), ("insight2000", "SOC window"),
                                              ("leaf2016", "SOC window")])
def test_a_plug_ins_band_is_not_called_its_window(name: str, expected: str) -> None:
    # The Volt's 16–20 % is where its strategy sustains charge; from full it drives down to it.
    assert plots.window_name(hevsim.load_vehicle(name).spec) == expected


def test_a_plot_shows_both_machines_of_a_power_split(tmp_path) -> None:
    vehicle = hevsim.load_vehicle("prius_jpn")
    path = plot_run(hevsim.simulate(vehicle, "nycc", 1.0), vehicle, tmp_path / "split.png")
    assert path.stat().st_size > 50_000


@pytest.mark.parametrize("name, cycle", [("insight2000", "nycc"), ("insight2000", "hwfet"), ("leaf2016", "udds"),
                                        ("advisor_small_series", "us06")])
@pytest.mark.parametrize("dt", [1.0, 0.1])
def test_battery_panel_sums_what_the_summary_reports(name: str, cycle: str, dt: float) -> None:
    """The panel's curves end at the summary's consumed, regenerated-by-braking and
    charged-by-the-engine energies, to round-off, at the default step too: the trace splits the
    terminal power by sign piece by piece (at 1 s, netting a step whose pieces both draw and
    charge put the Insight's NYCC consumption 1.2 % low)."""
    from hevsim.plots import battery_flows_kwh
    from hevsim.units import J_PER_KWH

    result = hevsim.simulate(name, cycle, dt, soc_initial=0.45 if name == "advisor_small_series" else None)
    flows, s = battery_flows_kwh(result.trace, result.summary.dt_s), result.summary
    for key, total_j in (("consumed", s.energy_consumed_j), ("regen", s.energy_regen_braking_j),
                         ("charge", s.energy_charge_engine_j)):
        assert flows[key][-1] == pytest.approx(total_j / J_PER_KWH, rel=1e-9, abs=1e-12), key
    assert flows["regen"][-1] > 0.0


@pytest.mark.parametrize("kind", sorted(TOPOLOGIES))
def test_every_mode_has_a_colour_of_its_own(kind: str) -> None:
    """The mode band tells each of a topology's modes apart (a mode without a style is grey)."""
    modes = TOPOLOGIES[kind].DECLARATION.modes
    assert set(modes) <= set(plots.MODE_STYLE)
    colours = [plots.MODE_STYLE[m][1] for m in modes]
    assert len(set(colours)) == len(colours), kind


def test_a_raw_hybrid_figure_says_what_its_battery_gave() -> None:
    summary = hevsim.simulate("advisor_small_series", "us06", 1.0, trace=False).summary
    assert summary.battery_net_energy_j > 0.0
    assert f"raw, battery {summary.battery_net_energy_j / 3.6e6:.3f} kWh out" in plots.default_title(summary)


def test_a_cold_conventional_car_shows_its_engine_warming_on_the_fuel_panel() -> None:
    """No SOC panel carries the engine temperature of a car without a battery: its fuel panel
    does, on a twin axis, from the 25 °C the FTP's first bag starts at."""
    from matplotlib.figure import Figure

    from hevsim import procedures

    vehicle = hevsim.load_vehicle("fusion2012")
    trace = procedures.ftp75(vehicle).raw[0].trace
    draw = next(draw for draw, _ in panels_of(trace, vehicle) if getattr(draw, "func", draw).__name__ == "fuel_panel")
    ax = Figure().add_subplot()
    draw(ax, trace["time_s"].to_numpy(), trace, 1.0)
    twins = [other for other in ax.figure.axes if other is not ax]
    assert len(twins) == 1
    temperature = twins[0].get_lines()[0].get_ydata()
    assert temperature[0] == pytest.approx(25.0, abs=1.0) and temperature[-1] > 60.0
