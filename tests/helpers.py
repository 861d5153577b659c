"""What the unit tests share: the shipped vehicle files, edits of them, and the CLI in-process."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import hevsim
from hevsim.cli import main

SHIPPED = Path(hevsim.__file__).parent / "vehicles"
DELETE = object()  # for ``edit``: remove the key
LBF_N, MPH_MPS = 4.4482216152605, 0.44704  # exact: 0.45359237 kg at 9.80665 m/s²; 1609.344 m in 3600 s


def spec(name: str) -> dict:
    """A shipped vehicle file, parsed."""
    return json.loads((SHIPPED / f"{name}.json").read_text(encoding="utf-8"))


def value_at(raw, path):
    """The value at ``path`` (a dotted string, or a tuple of keys and list indices)."""
    for key in path.split(".") if isinstance(path, str) else path:
        raw = raw[key]
    return raw


def edit(raw: dict, dotted: str | tuple, value) -> dict:
    """A copy of ``raw`` with the key at ``dotted`` (a dotted string, or a tuple of keys and list
    indices) set to ``value`` (or removed: ``DELETE``)."""
    raw = copy.deepcopy(raw)
    *parents, key = dotted.split(".") if isinstance(dotted, str) else dotted
    node = value_at(raw, parents)
    if value is DELETE:
        del node[key]
    else:
        node[key] = value
    return raw


def coast_down_of(raw: dict, units: str = "si", b_n_per_mps: float = 0.0) -> dict:
    """The vehicle file with its physical road load replaced by the same road load as coast-down
    coefficients: A = f_r·M·g + (T₀ + k·M)/r (its axle loss), C = ½·ρ·C_d·A_front, and ``b_n_per_mps``."""
    raw = copy.deepcopy(raw)
    chassis = raw["chassis"]
    rho, g, mass = chassis.get("air_density_kg_m3", 1.2), chassis.get("gravity_m_s2", 9.81), chassis["mass_kg"]
    axle_nm = chassis.pop("axle_loss_torque_nm", 0.0) + chassis.pop("axle_loss_torque_per_kg_nm", 0.0) * mass
    a = chassis.pop("rolling_resistance_coefficient") * mass * g + axle_nm / chassis["wheel_radius_m"]
    c = 0.5 * rho * chassis.pop("drag_coefficient") * chassis.pop("frontal_area_m2")
    if units == "si":
        chassis["coast_down"] = {"units": "si", "a_n": a, "b_n_per_mps": b_n_per_mps, "c_n_per_mps2": c}
    else:
        chassis["coast_down"] = {"units": "lbf_mph", "a_lbf": a / LBF_N, "b_lbf_per_mph": b_n_per_mps * MPH_MPS / LBF_N,
                                 "c_lbf_per_mph2": c * MPH_MPS**2 / LBF_N}
    return raw


def write_vehicle(tmp_path: Path, raw: dict | str, name: str = "car.json") -> Path:
    """A vehicle file in a folder of its own; its tables are found among the shipped ones."""
    path = tmp_path / name
    path.write_text(raw if isinstance(raw, str) else json.dumps(raw, indent=2), encoding="utf-8")
    return path


def in_process(args: list[str], capsys) -> tuple[int, str, str]:
    """Run ``main(args)``; argparse's usage errors arrive as SystemExit."""
    try:
        code = main(args)
    except SystemExit as exit_:
        code = exit_.code
    out, err = capsys.readouterr()
    return code, out, err
