"""The power split's tables at load time (vehicles/split_tables.py): FC_PRIUS_JPN's fuel map
masked where the engine cannot run or the map cannot be believed, and the engine's
best-efficiency line. Figures: src/hevsim/vehicles/data/SOURCES.md (the table's own flags
``within_max_torque_derived`` and ``fuel_plateau_in_source``; peak brake efficiency 0.3733 at
2500 rpm, 85.02 N·m once those cells are left out)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

import hevsim
from hevsim.vehicles import split_tables
from hevsim.vehicles.loader import SHIPPED_DATA

FUEL_MAP = pd.read_csv(str(SHIPPED_DATA / "prius_jpn_engine_fuel_map.csv"))
LHV = 42_600.0


def flags(column: str) -> np.ndarray:
    return FUEL_MAP.pivot(index="speed_rad_s", columns="torque_Nm", values=column).to_numpy()


def test_masked_cells_are_the_sources_flagged_ones() -> None:
    """Above the torque curve or on a plateau: exactly the cells the data's own flags mark."""
    v = hevsim.load_vehicle("prius_jpn")
    fuel = flags("fuel_rate_g_s")
    torque = np.sort(FUEL_MAP.torque_Nm.unique())
    full_load = np.interp(np.sort(FUEL_MAP.speed_rad_s.unique()), v.maps.engine_speed_rad_s[0],
                          v.maps.engine_full_load_nm)
    expected = (flags("within_max_torque_derived") == 0) | (flags("fuel_plateau_in_source") == 1)
    assert np.array_equal(split_tables.unreachable_cells(torque, fuel, full_load), expected)


def test_masked_map_peaks_where_the_data_says() -> None:
    """Best brake efficiency of the masked map 0.3733 (226.4 g/kWh) at 2500 rpm, 85.02 N·m;
    the raw map's 0.475 at 1000 rpm is gone: a masked cell reads no more than the last believable
    cell of its speed row."""
    m = hevsim.load_vehicle("prius_jpn").maps
    speed, torque = np.meshgrid(m.fuel_speed_rad_s[0], m.fuel_torque_nm[0], indexing="ij")
    efficiency = speed * torque / (m.fuel_rate_g_s * LHV)
    good = (flags("within_max_torque_derived") == 1) & (flags("fuel_plateau_in_source") == 0)
    i, j = np.unravel_index(np.argmax(np.where(good, efficiency, 0.0)), efficiency.shape)
    assert efficiency[i, j] == pytest.approx(0.3733, abs=5e-5)
    assert speed[i, j] * 30 / np.pi == pytest.approx(2500.0) and torque[i, j] == pytest.approx(85.0212)
    assert efficiency.max() <= efficiency[i, j] * (1.0 + 1e-12)


def test_masked_map_is_the_source_where_believable() -> None:
    m = hevsim.load_vehicle("prius_jpn").maps
    good = (flags("within_max_torque_derived") == 1) & (flags("fuel_plateau_in_source") == 0)
    assert np.array_equal(m.fuel_rate_g_s[good], flags("fuel_rate_g_s")[good])


def test_best_efficiency_line_is_reachable_and_rises() -> None:
    """Every point of the line within the torque curve and the speed range; speed never falls
    as power rises; its top is the curve's most power (42.71 kW at 4000 rpm, ADVISOR)."""
    v = hevsim.load_vehicle("prius_jpn")
    m, e = v.maps, v.spec.engine
    power, speed = m.line_power_w[0], m.line_speed_rad_s
    assert np.all(np.diff(speed) >= 0.0)
    assert np.all((speed >= e.idle_speed_rad_s) & (speed <= e.max_speed_rad_s))
    assert np.all(power / speed <= np.interp(speed, m.engine_speed_rad_s[0], m.engine_full_load_nm) * (1 + 1e-9))
    assert power[-1] == pytest.approx(42_714.0, rel=1e-3)


def test_a_line_whose_top_power_rounds_above_the_curve_is_drawn(tmp_path) -> None:
    """The curve's most power over the speed that gives it can land an ulp above the curve: the
    shipped curve raised by 1e-9 N·m had left the top power no speed, and loading the car raised
    NumPy's ValueError (argmin of an empty sequence)."""
    curve = pd.read_csv(str(SHIPPED_DATA / "prius_jpn_engine_torque_limits.csv"))
    curve["max_torque_Nm"] += 1e-9
    curve.to_csv(tmp_path / "curve.csv", index=False)
    raw = json.loads((SHIPPED_DATA.parent / "prius_jpn.json").read_text(encoding="utf-8"))
    raw["engine"]["torque_curves_file"] = "curve.csv"
    (tmp_path / "car.json").write_text(json.dumps(raw))
    m = hevsim.load_vehicle(tmp_path / "car.json").maps
    assert m.line_power_w[0][-1] == pytest.approx(42_714.0, rel=1e-3)
