"""Vehicle files of every ``powertrain.kind``: the shipped ones, the command line on them, bad
input, and the cache of loaded vehicles.

Kinds: the ``powertrain.kind`` of src/hevsim/vehicles/*.json. Bad input (hevsim.errors,
hevsim.vehicles.loader): one line ``FILE: dotted.key: expected ...``, and exit status 2 from the
command line with nothing on stdout and no file written.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import pytest

import hevsim
from hevsim.errors import InputError
from hevsim.powertrains import TOPOLOGIES
from hevsim.vehicles import load_vehicle

from ..helpers import DELETE, edit, in_process, spec, write_vehicle

KINDS = {"thesis": "ima_parallel", "insight2000": "ima_parallel", "advisor_small_conventional": "conventional",
         "fusion2012": "conventional", "leaf2016": "bev", "advisor_small_series": "series",
         "volt2016": "series", "prius_jpn": "power_split"}


# --- the shipped vehicles -----------------------------------------------------------------------

def test_vehicles_command_lists_every_vehicle_with_its_kind(capsys) -> None:
    code, out, err = in_process(["vehicles"], capsys)
    assert code == 0 and err == ""
    header, *rows = out.splitlines()
    assert header.split()[:3] == ["vehicle", "kind", "description"]
    listed = {row.split()[0]: row.split()[1] for row in rows}
    assert listed == KINDS


@pytest.mark.parametrize("name", sorted(KINDS))
def test_shipped_vehicle_has_the_kind_of_its_file(name: str) -> None:
    assert load_vehicle(name).kind == spec(name)["powertrain"]["kind"] == KINDS[name]


def test_run_command_on_a_bev_prints_its_energy_per_distance(capsys) -> None:
    """leaf2016 on UDDS: no fuel, a positive finite kWh/100 km, the library's own figures."""
    code, out, err = in_process(["run", "--vehicle", "leaf2016", "--cycle", "udds", "--format", "json"], capsys)
    assert code == 0, err
    report = json.loads(out)
    assert report["fuel_g"] == 0.0 and report["fuel_energy_j"] == 0.0 and report["fuel_l"] == 0.0
    for key in ("wall_kwh_per_100km", "battery_net_kwh_per_100km"):
        assert isinstance(report[key], float) and math.isfinite(report[key]) and report[key] > 0.0, key
    assert report["powertrain_kind"] == "bev"
    library = hevsim.simulate("leaf2016", "udds", report["dt_s"], trace=False).summary
    assert report["wall_kwh_per_100km"] == pytest.approx(library.wall_kwh_per_100km, rel=1e-12)
    assert report["battery_net_kwh_per_100km"] == pytest.approx(library.battery_net_kwh_per_100km, rel=1e-12)


# --- bad input ----------------------------------------------------------------------------------

BAD = [
    pytest.param(edit(spec("leaf2016"), "powertrain.kind", DELETE), "powertrain.kind", id="bev-kind-missing"),
    pytest.param(edit(spec("leaf2016"), "powertrain.kind", "fuel_cell"), "powertrain.kind", id="unknown-kind"),
    pytest.param(edit(spec("leaf2016"), "engine", spec("fusion2012")["engine"]), "engine", id="bev-with-engine"),
    pytest.param(edit(spec("leaf2016"), "battery.capacity_kwh", -30.0), "battery.capacity_kwh",
                 id="bev-negative-capacity"),
    pytest.param(edit(spec("leaf2016"), "machine.model", "induction"), "machine.model", id="bev-unknown-machine"),
    pytest.param(edit(spec("leaf2016"), "machine.max_torque_nm", -250.0), "machine.max_torque_nm",
                 id="bev-negative-torque-limit"),
    # A full manual gearbox (advisor_small_conventional's) behind fusion2012's efficiency-curve
    # engine, which knows no engine speed: the combination is refused, naming either of the two
    # keys that make it.
    pytest.param(edit(spec("fusion2012"), "transmission", spec("advisor_small_conventional")["transmission"]),
                 ("transmission.model", "engine.model"), id="manual-gearbox-with-efficiency-curve-engine"),
    pytest.param(edit(spec("advisor_small_conventional"), "motor", spec("insight2000")["motor"]), "motor",
                 id="conventional-with-motor"),
    pytest.param(edit(spec("prius_jpn"), "generator", DELETE), "generator", id="power-split-without-generator"),
    pytest.param(edit(spec("prius_jpn"), "transmission", spec("insight2000")["transmission"]), "transmission",
                 id="power-split-with-gearbox"),
    pytest.param(edit(spec("prius_jpn"), "planetary.ring_teeth", 20), "planetary",
                 id="power-split-ring-smaller-than-sun"),
    pytest.param(edit(spec("prius_jpn"), "brakes.regen_shares", [0.0, 0.5]), "brakes",
                 id="power-split-regen-curve-lengths"),
    pytest.param(edit(spec("prius_jpn"), "battery.soc_initial", 0.9), "battery",
                 id="power-split-soc-outside-window"),
    pytest.param(edit(spec("prius_jpn"), "control.strategy", "honda_ima"), "control.strategy",
                 id="power-split-unknown-strategy"),
]


@pytest.mark.parametrize("raw, key", BAD)
def test_bad_vehicle_file_is_one_line_naming_file_and_key(tmp_path: Path, raw: dict, key: str | tuple) -> None:
    path = write_vehicle(tmp_path, raw)
    with pytest.raises(InputError) as caught:
        load_vehicle(path)
    message = str(caught.value)
    keys = key if isinstance(key, tuple) else (key,)
    assert "\n" not in message
    assert caught.value.field in keys, message
    assert message.startswith(f"{path}: {caught.value.field}: expected "), message


@pytest.mark.parametrize("raw, key", BAD)
def test_bad_vehicle_file_exits_2_writing_nothing(tmp_path: Path, capsys, raw: dict, key: str | tuple) -> None:
    path = write_vehicle(tmp_path, raw)
    trace = tmp_path / "trace.csv"
    code, out, err = in_process(["run", "--vehicle", str(path), "--cycle", "udds", "--trace", str(trace)], capsys)
    assert code == 2
    assert out == "" and not trace.exists()
    assert err.count("\n") == 1 and err.startswith(f"hevsim: error: {path}: "), err


def test_unknown_kind_names_the_kinds_allowed(tmp_path: Path) -> None:
    path = write_vehicle(tmp_path, edit(spec("leaf2016"), "powertrain.kind", "fuel_cell"))
    with pytest.raises(InputError, match="ima_parallel, conventional, bev, series, power_split, got 'fuel_cell'"):
        load_vehicle(path)


@pytest.mark.parametrize("vehicle, component, kind", [("leaf2016", "engine", "bev"),
                                                      ("advisor_small_conventional", "motor", "conventional")])
def test_component_foreign_to_the_kind_is_named_as_such(tmp_path: Path, vehicle: str, component: str,
                                                        kind: str) -> None:
    donor = spec("fusion2012")["engine"] if component == "engine" else spec("insight2000")["motor"]
    path = write_vehicle(tmp_path, edit(spec(vehicle), component, donor))
    with pytest.raises(InputError, match=f": {component}: expected no such component for a {kind} vehicle"):
        load_vehicle(path)


# --- the cache of loaded vehicles ----------------------------------------------------------------

def test_loading_a_shipped_vehicle_twice_gives_the_same_object() -> None:
    assert load_vehicle("leaf2016") is load_vehicle("leaf2016")


def test_rewritten_vehicle_file_is_read_again(tmp_path: Path) -> None:
    """A copy of leaf2016.json loaded, then its mass changed: the next load has the new mass."""
    raw = spec("leaf2016")
    path = write_vehicle(tmp_path, raw)
    first = load_vehicle(path)
    assert load_vehicle(path) is first
    assert first.spec.chassis.mass_kg == 1636.03
    path.write_text(json.dumps(edit(raw, "chassis.mass_kg", 1800.0), indent=2), encoding="utf-8")
    stamp = os.stat(path)
    os.utime(path, ns=(stamp.st_atime_ns, stamp.st_mtime_ns + 2_000_000_000))
    second = load_vehicle(path)
    assert second is not first
    assert second.spec.chassis.mass_kg == 1800.0
    assert second.parameters[TOPOLOGIES["bev"].DECLARATION.P.MASS_KG] == 1800.0
    assert first.spec.chassis.mass_kg == 1636.03  # the first object is not changed under its holder


def test_a_file_rewritten_within_one_clock_tick_is_read_again(tmp_path: Path) -> None:
    """A coarse file-system clock can leave a rewritten file's modification time as it was; its
    size (here) or inode still shows the change."""
    raw = spec("leaf2016")
    path = write_vehicle(tmp_path, raw)
    stamp = os.stat(path)
    first = load_vehicle(path)
    path.write_text(json.dumps(edit(raw, "chassis.mass_kg", 1800.5), indent=2), encoding="utf-8")
    os.utime(path, ns=(stamp.st_atime_ns, stamp.st_mtime_ns))  # the same modification time
    assert load_vehicle(path).spec.chassis.mass_kg == 1800.5 != first.spec.chassis.mass_kg
