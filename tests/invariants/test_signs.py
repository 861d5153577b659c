"""Sign conventions of the power flows, step by step in the trace (insight2000 and thesis, UDDS).

Trace conventions (hevsim.powertrains.ima_hybrid): the machine's torque is > 0 motoring, < 0
generating; ``motor_electrical_w`` and ``battery_terminal_w`` are > 0 out of the battery; a
restart's cranking (``cranking_w``, drawn through the machine) is part of ``motor_electrical_w``.
"""

from __future__ import annotations

import numpy as np
import pytest

import hevsim
from hevsim.powertrains.loop import gap_left
from hevsim.procedures import parameter

DT = 0.1
ROUND_OFF = 1e-9
# The crank's modes in which the engine is stopped, and those in which it is coupled to the
# gearbox (the clutch engaged).
STOPPED = ("idle_stop", "engine_off")
ENGAGED = ("drive", "fuel_cut")


def one_piece(trace, vehicle) -> np.ndarray:
    """The steps the loop drives in one piece, whose every column is thus one operating point (a
    step split where a choice changes records its flows as the means over its pieces, its other
    columns from its longest piece): those whose speed, from its start to the speed the driver
    aims at, crosses none of the speeds at which a choice of the hybrid can change (an upshift
    speed; the gearbox input at the engine's idle or launch speed, in any gear; the strategy's
    lowest regeneration speed and its engine-off speed), the gear's minimum time does not run
    out and the gear does not change."""
    r = vehicle.spec.chassis.wheel_radius_m
    ratios = vehicle.maps.overall_ratios * parameter(vehicle, "final_drive_scale")
    edges = np.concatenate([vehicle.maps.upshift_speeds_mps,
                            parameter(vehicle, "engine_idle_speed_rad_s") * r / ratios,
                            parameter(vehicle, "engine_launch_speed_rad_s") * r / ratios,
                            [parameter(vehicle, "regen_min_speed_mps"),
                             parameter(vehicle, "engine_off_below_speed_mps")]])
    desired, speed = trace.speed_desired_mps.to_numpy(), trace.speed_mps.to_numpy()
    desired_next = np.append(desired[1:], desired[-1])
    aim = np.maximum(desired_next - (desired - speed) * gap_left(DT), 0.0)
    low, high = np.minimum(speed, aim), np.maximum(speed, aim)
    crossed = ((edges[None, :] >= low[:, None]) & (edges[None, :] <= high[:, None])).any(axis=1)
    crossed[-1] = True  # the last step's aim is not in the trace
    # cut where the gear's minimum time runs out (crank.settle_share), or where the gear changed
    # (a kick-down or its end found within the step: crank.gear_crossing)
    held_s = parameter(vehicle, "min_time_in_gear_s") - trace.time_in_gear_s.to_numpy()
    settles = (trace.engaged_gear.to_numpy() > 0.0) & (held_s > 0.0) & (held_s < DT)
    shifted = trace.shift_reason.astype(str).to_numpy() != "none"
    return ~(crossed | settles | shifted)


@pytest.fixture(scope="module", params=["insight2000", "thesis"])
def trace_and_vehicle(request):
    vehicle = hevsim.load_vehicle(request.param)
    trace = hevsim.simulate(vehicle, "udds", DT).trace
    return trace, vehicle


@pytest.fixture(scope="module")
def trace(trace_and_vehicle):
    return trace_and_vehicle[0]


@pytest.fixture(scope="module")
def points(trace_and_vehicle):
    """The rows of the steps driven in one piece (most of them)."""
    trace, vehicle = trace_and_vehicle
    single = one_piece(trace, vehicle)
    assert single.mean() > 0.5
    return trace[single]


def in_mode(trace, *modes: str):
    return trace[trace["mode"].isin(modes)]


def test_the_trace_names_every_mode_of_the_hybrid(trace):
    assert list(trace["mode"].cat.categories) == ["idle", "launch", "drive", "fuel_cut", "engine_off", "idle_stop",
                                                  "assist", "charge", "regen"]


def test_regen_charges_the_battery(trace_and_vehicle, points):
    """Regeneration: braking through the closed clutch (the crank turning with the wheels),
    generator torque < 0, electrical power into the battery (< 0), no restart."""
    regen = in_mode(points, "regen")
    assert len(regen) > 0
    assert (regen.wheel_torque_asked_nm < 0).all()
    assert turning_with_the_wheels(regen, trace_and_vehicle[1]).all()
    assert (regen.motor_torque_nm < 0).all() and (regen.motor_electrical_w < 0).all()
    assert (regen.cranking_w == 0).all()


def test_assist_discharges_the_battery(points):
    """Assist: motor torque > 0, power out of the battery (> 0), current positive."""
    assist = in_mode(points, "assist")
    assert len(assist) > 0
    assert (assist.motor_torque_nm > 0).all() and (assist.motor_electrical_w > 0).all()
    assert (assist.battery_terminal_w > 0).all() and (assist.battery_current_a > 0).all()


def test_charge_is_the_engine_driving_the_generator(trace_and_vehicle, points):
    """Charge (Honda's rule below charge_below_soc): generator torque < 0, electrical power into
    the battery (< 0), the engine running and fuelled."""
    vehicle = trace_and_vehicle[1]
    charge = in_mode(points, "charge")
    if vehicle.strategy == "thesis_rules":  # the thesis's rules never charge from the engine
        assert len(charge) == 0
        return
    assert len(charge) > 0
    assert (charge.motor_torque_nm < 0).all() and (charge.motor_electrical_w - charge.cranking_w < 0).all()
    assert (charge.fuel_rate_g_s > 0).all()


def test_motoring_draws_more_than_shaft_power_and_generating_returns_less(points):
    """Shaft power T·ω of the machine on the crank against its electrical power (a restart's
    cranking, which goes to the crank's inertia and friction, left out)."""
    shaft_w = points.motor_torque_nm * points.engine_speed_rad_s
    electrical_w = points.motor_electrical_w - points.cranking_w
    motoring, generating = shaft_w > 1.0, shaft_w < -1.0
    assert motoring.sum() > 0 and generating.sum() > 0
    assert (electrical_w[motoring] > shaft_w[motoring]).all()
    assert (electrical_w[generating] < 0).all()
    assert (electrical_w[generating].abs() < shaft_w[generating].abs()).all()


def test_the_battery_powers_the_machine_and_the_accessories(trace):
    """At the terminals: the machine's electrical power plus the accessories', to round-off."""
    terminal = trace.battery_terminal_w.to_numpy()
    parts = (trace.motor_electrical_w + trace.accessory_w).to_numpy()
    assert np.allclose(terminal, parts, rtol=0.0, atol=ROUND_OFF * (1.0 + np.abs(parts).max()))


def test_cells_give_more_than_the_terminals_and_take_less(points):
    """battery_chemical_w: the cells' side; the terminals get less on discharge, the cells
    less on charge (a lossless battery, the thesis's, gives exactly what it takes)."""
    chemical, terminal = points.battery_chemical_w.to_numpy(), points.battery_terminal_w.to_numpy()
    assert (chemical >= terminal - ROUND_OFF * (1.0 + np.abs(terminal))).all()
    assert (np.sign(chemical[terminal != 0]) == np.sign(terminal[terminal != 0])).all()


def test_no_fuel_when_the_engine_is_off_or_motored(trace, points):
    off = points[points["mode"].isin(STOPPED + ("fuel_cut",))]
    assert len(off) > 0
    fuelled = off[off.fuel_rate_g_s != 0.0]
    assert [f"{row.mode} at t = {row.time_s:.6g} s: fuel {row.fuel_rate_g_s:.3g} g/s"
            for row in fuelled.head(5).itertuples()] == []
    assert (trace.fuel_rate_g_s >= 0.0).all()


def test_friction_brakes_only_brake(trace_and_vehicle):
    """The friction brakes push backwards only, and only against what the powertrain delivers
    beyond the force asked (braking less than asked): F_friction = max(T_w − T_asked, 0)/r."""
    trace, vehicle = trace_and_vehicle
    r = vehicle.spec.chassis.wheel_radius_m
    asked, delivered = trace.wheel_torque_asked_nm.to_numpy(), trace.wheel_torque_nm.to_numpy()
    friction = trace.friction_brake_force_n.to_numpy()
    assert (friction >= 0.0).all()
    excess_n = np.maximum(delivered - asked, 0.0) / r
    np.testing.assert_allclose(friction, excess_n, rtol=0.0, atol=ROUND_OFF * (1.0 + np.abs(asked).max() / r))
    assert (friction > ROUND_OFF * (1.0 + np.abs(asked) / r)).sum() > 0  # they do brake, beyond round-off


def test_speed_never_negative_and_distance_grows(trace):
    assert (trace.speed_mps >= 0.0).all()
    assert (np.diff(trace.distance_m) >= 0.0).all()


def test_engine_turns_at_or_above_idle_whenever_it_runs(trace_and_vehicle):
    """Stopped at the end of a step only when the mode says so; running, at idle or faster."""
    trace, vehicle = trace_and_vehicle
    idle = vehicle.spec.engine.idle_speed_rad_s
    stopped = trace["mode"].isin(STOPPED).to_numpy()
    assert stopped.sum() > 0
    assert (stopped == (trace.engine_speed_end_rad_s == 0).to_numpy()).all()
    running = trace[~stopped]
    assert (running.engine_speed_rad_s >= idle * (1.0 - ROUND_OFF)).all()
    assert (running.engine_speed_end_rad_s >= idle * (1.0 - ROUND_OFF)).all()


def test_a_launch_slips_at_the_launch_speed_or_no_faster_than_the_torque_asks(trace_and_vehicle, points):
    """The clutch slips with the engine at its launch speed, or above it only where that speed
    cannot give the torque: the engine is then at its full load, or the clutch barely slips (the
    crank, able to give the torque, cannot also accelerate with the car)."""
    trace, vehicle = trace_and_vehicle
    launch = vehicle.spec.engine.launch_speed_rad_s
    launching = in_mode(points, "launch")
    assert len(launching) > 0
    speed = launching.engine_speed_rad_s.to_numpy()
    assert (speed >= launch * (1.0 - ROUND_OFF)).all()
    raised = launching[speed > launch * (1.0 + ROUND_OFF)]
    m, r = vehicle.maps, vehicle.spec.chassis.wheel_radius_m
    full_load = np.interp(raised.engine_speed_rad_s, m.engine_speed_rad_s[0], m.engine_full_load_nm)
    ratio = m.overall_ratios[raised.gear.to_numpy().astype(int) - 1] * parameter(vehicle, "final_drive_scale")
    input_speed = (raised.speed_mps + 0.5 * raised.acceleration_mps2 * DT).to_numpy() / r * ratio
    at_full_load = raised.engine_torque_nm.to_numpy() >= full_load * (1.0 - 1e-6)
    barely_slipping = np.isclose(raised.engine_speed_rad_s.to_numpy(), input_speed, rtol=1e-6)
    assert (at_full_load | barely_slipping).all()


def turning_with_the_wheels(trace, vehicle) -> np.ndarray:
    """Steps that end with the crank at the wheels' speed times the overall ratio of their gear."""
    ratio = vehicle.maps.overall_ratios[trace.gear.to_numpy() - 1] * parameter(vehicle, "final_drive_scale")
    end = trace.engine_speed_end_rad_s.to_numpy()
    return (end > 0.0) & np.isclose(end, trace.wheel_speed_end_rad_s.to_numpy() * ratio, rtol=1e-12, atol=0.0)


def test_engaged_only_with_the_input_shaft_at_idle_or_faster(trace_and_vehicle):
    """The clutch engaged (the state's ``engaged_gear`` at the start of the next step) only with
    the crank turning with the wheels through that gear, at idle or faster; in the crank's
    engaged modes (drive, fuel_cut) always."""
    trace, vehicle = trace_and_vehicle
    idle = vehicle.spec.engine.idle_speed_rad_s
    single = one_piece(trace, vehicle)[:-1]  # the state a step leaves is its last piece's
    head = trace.iloc[:-1]
    engaged_after = trace.engaged_gear.to_numpy()[1:] > 0
    ended = head[single & engaged_after]
    assert len(ended) > 0
    assert (trace.engaged_gear.to_numpy()[1:][single & engaged_after] == ended.gear.to_numpy()).all()
    assert turning_with_the_wheels(ended, vehicle).all()
    assert (ended.engine_speed_end_rad_s >= idle * (1.0 - ROUND_OFF)).all()
    in_engaged_mode = single & head["mode"].isin(ENGAGED).to_numpy()
    assert in_engaged_mode.sum() > 0 and engaged_after[in_engaged_mode].all()


def test_a_step_ending_engaged_leaves_its_gear_engaged(trace_and_vehicle):
    """Assist, charge and regen are the machine's share of a step; where the crank ends it turning
    with the wheels through its gear (the clutch closed), the next step starts in that gear
    engaged, as after drive or fuel_cut: the gear's minimum time and the braking hold count
    from there."""
    trace, vehicle = trace_and_vehicle
    head = trace.iloc[:-1]
    machine = (one_piece(trace, vehicle)[:-1] & head["mode"].isin(("assist", "charge", "regen")).to_numpy()
               & turning_with_the_wheels(head, vehicle))
    assert machine.sum() > 0
    next_engaged = trace.engaged_gear.to_numpy()[1:]
    wrong = np.flatnonzero(machine & (next_engaged != head.gear.to_numpy()))
    assert [f"step {k} (t = {head.time_s.iloc[k]:.6g} s, {head['mode'].iloc[k]} in gear {head.gear.iloc[k]}): "
            f"next step engaged_gear {next_engaged[k]:g}" for k in wrong[:5]] == []
