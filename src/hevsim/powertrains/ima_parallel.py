"""The Honda IMA parallel hybrid: engine and motor on one crankshaft, a launch clutch, a
5-speed manual gearbox, the wheels. One fixed step of the forward-facing model, and the loop,
compiled three ways: ``run`` for one run, ``run_traced`` for one run with its per-step trace,
``run_variants`` for many variants of the vehicle at once.

Forward-facing: the driver sees only the speed error and presses pedals; the powertrain
delivers what its limits allow; the speed follows by integrating dv/dt = ΣF/M_eff (replacing
the thesis's eq. 25, SPEC.md §2.1). Forces and torques are taken at the start of the step;
every power flow is evaluated at the step's mean speed, so the energy terms add up exactly to
the change in kinetic energy over the step and the balance closes to round-off.
"""

from __future__ import annotations

import numpy as np
from numba import prange

from ..components import battery, engine, engine_thermal, motor, transmission, vehicle
from ..components.interpolation import KNOTS, cell_near, lerp
from ..control import driver as drivers
from ..control.power_management import honda_ima, thesis_rules
from ..jit import compiled, compiled_parallel, inlined
from .layout import Clutch, Col, DriverKind, Limit, Mode, P, StrategyKind, Tot

# The fuel map's look-up, inlined here: as a call it would pass each of its three arrays as seven words.
engine_fuel_rate = inlined(engine.fuel_rate.py_func)


@inlined
def scaled_torque_limit(speed_rad_s: float, limit_speed: np.ndarray, max_torque: np.ndarray, p: np.ndarray,
                        near: int) -> tuple[float, int]:
    """The machine's torque limit, N·m, times its torque scale (a larger or smaller motor), and the cell read."""
    limit, i = motor.torque_limit(speed_rad_s, limit_speed, max_torque, near)
    return p[P.MOTOR_TORQUE_SCALE] * limit, i


@inlined
def scaled_efficiency(speed_rad_s: float, torque_nm: float, map_speed: np.ndarray, map_torque: np.ndarray,
                      efficiency_map: np.ndarray, p: np.ndarray,
                      near: tuple[int, int]) -> tuple[float, tuple[int, int]]:
    """Efficiency of the torque-scaled machine: its map read at the same fraction of its torque
    (ADVISOR's mc_trq_scale convention), so a scaled motor keeps the map's shape; and the cell read."""
    return motor.efficiency(speed_rad_s, torque_nm / p[P.MOTOR_TORQUE_SCALE], map_speed, map_torque,
                            efficiency_map, near)


@inlined
def crank_capacity_nm(gear: int, full_load_nm: float, motor_max_nm: float, p: np.ndarray) -> float:
    """Most crank torque the strategy will deliver at full throttle, N·m (no assist in 1st for
    Honda, none in 1st for the thesis either)."""
    if gear == 0:
        return full_load_nm
    if int(p[P.STRATEGY_KIND]) == StrategyKind.HONDA_IMA:
        return full_load_nm + p[P.ASSIST_MAX_FRACTION] * motor_max_nm
    return full_load_nm + motor_max_nm


@inlined
def limit_motor(torque_nm: float, speed_rad_s: float, t_max: float, soc: float, accessory_w: float,
                open_circuit_v: float, r_discharge: float, r_charge: float, map_speed: np.ndarray,
                map_torque: np.ndarray, efficiency_map: np.ndarray, p: np.ndarray, near: tuple[int, int]):
    """Cap a motor torque request by the machine's curve (``t_max``, N·m, at this speed), the SOC
    window and the battery's power limits (SPEC.md §2.5). Returns (torque N·m, Limit, the
    machine's efficiency at that torque, so the power flows need not look it up again, and the
    efficiency map's cell last read). At zero torque the efficiency returned is 1: any value
    gives zero electrical power there."""
    if speed_rad_s <= 0.0:
        return 0.0, Limit.NONE, 1.0, near
    limit = Limit.NONE
    if abs(torque_nm) > t_max:
        torque_nm = min(max(torque_nm, -t_max), t_max)
        limit = Limit.MOTOR_TORQUE
    if torque_nm > 0.0 and soc <= p[P.SOC_LOW]:
        return 0.0, Limit.SOC_LOW, 1.0, near
    if torque_nm < 0.0 and soc >= p[P.SOC_HIGH]:
        return 0.0, Limit.SOC_HIGH, 1.0, near
    if torque_nm == 0.0:
        return 0.0, limit, 1.0, near
    eta, near = scaled_efficiency(speed_rad_s, torque_nm, map_speed, map_torque, efficiency_map, p, near)
    terminal_w = motor.electrical_power(torque_nm, speed_rad_s, eta) + accessory_w
    discharge_max = battery.discharge_power_limit(open_circuit_v, r_discharge, p[P.BATTERY_MIN_VOLTAGE_V])
    charge_max = battery.charge_power_limit(open_circuit_v, r_charge, p[P.BATTERY_MAX_VOLTAGE_V])
    if terminal_w > discharge_max:
        torque_nm = max(motor.torque_for_electrical_power(discharge_max - accessory_w, speed_rad_s, eta), 0.0)
        limit = Limit.BATTERY_POWER
    elif terminal_w < -charge_max:
        torque_nm = min(motor.torque_for_electrical_power(-charge_max - accessory_w, speed_rad_s, eta), 0.0)
        limit = Limit.BATTERY_POWER
    else:
        return torque_nm, limit, eta, near
    if torque_nm == 0.0:
        return 0.0, limit, 1.0, near
    eta, near = scaled_efficiency(speed_rad_s, torque_nm, map_speed, map_torque, efficiency_map, p, near)
    return torque_nm, limit, eta, near


@inlined
def wheel_output(input_nm: float, gear: int, ratio: float, wheel_speed_rad_s: float, loss_speed: np.ndarray,
                 loss_torque: np.ndarray, loss_nm: np.ndarray, near: tuple[int, int]):
    """Wheel torque, N·m, for a crank torque through this gear, and the loss map's cell last read."""
    loss = 0.0
    if wheel_speed_rad_s > 0.0:
        loss, near = transmission.loss_torque(gear, wheel_speed_rad_s, ratio * input_nm, loss_speed, loss_torque,
                                              loss_nm, near)
    return transmission.wheel_torque(input_nm, ratio, loss, wheel_speed_rad_s), near


def compile_loop(record: bool):
    """The loop, compiled with (``record``) or without its per-step trace. ``record`` is a
    constant of the compiled code (numba freezes a closure's variables), so the loop without a
    trace carries none of its code; numba caches the two apart."""

    @compiled
    def drive(p: np.ndarray, maps, speed_desired_mps: np.ndarray, grade: np.ndarray, band_low_mps: np.ndarray,
              band_high_mps: np.ndarray, dt_s: float, totals: np.ndarray, trace: np.ndarray) -> None:
        """Simulate the cycle given at uniform steps of ``dt_s``; fill ``totals`` (and ``trace``
        rows, one per step, if ``record``). No allocation inside the loop; a look-up whose inputs
        have not changed since it was last made is not made again."""
        # Unpacked once, so that each look-up in the loop is handed only the arrays it reads.
        (engine_speed_rad_s, engine_full_load_nm, engine_closed_throttle_nm, fuel_speed_rad_s, fuel_torque_nm,
         fuel_rate_g_s, motor_limit_speed_rad_s, motor_max_torque_nm, motor_speed_rad_s, motor_torque_nm,
         motor_efficiency, battery_soc, battery_open_circuit_v, battery_discharge_resistance_ohm,
         battery_charge_resistance_ohm, overall_ratios, upshift_speeds_mps, gearbox_speed_rad_s,
         gearbox_torque_nm, gearbox_loss_nm) = maps
        # Constants of the run, read once: the loop's stores to ``totals`` might alias ``p`` for all the
        # compiler knows, so it would reload them, and divide by them, at every step.
        r = p[P.WHEEL_RADIUS_M]
        mass = p[P.MASS_KG]
        g = p[P.GRAVITY_M_S2]
        idle = p[P.ENGINE_IDLE_SPEED_RAD_S]
        launch = p[P.ENGINE_LAUNCH_SPEED_RAD_S]
        accessory_w = p[P.ACCESSORY_LOAD_W]
        final_drive_scale = p[P.FINAL_DRIVE_SCALE]
        strategy = int(p[P.STRATEGY_KIND])
        driver_kind = int(p[P.DRIVER_KIND])
        capacity_ah = p[P.BATTERY_CAPACITY_AH]
        coulombic = p[P.BATTERY_COULOMBIC_EFFICIENCY]
        heat_capacity = p[P.ENGINE_HEAT_CAPACITY_J_PER_K]
        conductance = p[P.ENGINE_CONDUCTANCE_W_PER_K]
        ambient = p[P.AMBIENT_C]
        exhaust_low, exhaust_high = p[P.EXHAUST_FRACTION_AT_LOW_SPEED], p[P.EXHAUST_FRACTION_AT_HIGH_SPEED]
        fuel_low_w, fuel_high_w = fuel_speed_rad_s[KNOTS, 0], fuel_speed_rad_s[KNOTS, -1]
        lhv = p[P.FUEL_LHV_J_PER_G]
        c0, c2, j_wheel, j_crank = (p[P.MASS_FACTOR_CONSTANT], p[P.MASS_FACTOR_PER_RATIO_SQ], p[P.WHEEL_INERTIA_KG_M2],
                                    p[P.CRANK_INERTIA_KG_M2])

        totals[:] = 0.0
        v = speed_desired_mps[0]
        soc = p[P.SOC_INITIAL]
        integral_m = 0.0
        distance = 0.0
        thermal = p[P.THERMAL_MODEL] > 0.0
        thermostat = p[P.THERMOSTAT_C]
        temperature = p[P.ENGINE_TEMPERATURE_INITIAL_C] if thermal else thermostat
        totals[Tot.SOC_MIN] = soc
        totals[Tot.SOC_MAX] = soc
        curves_at_w = np.nan  # the crank speed the full-load, closed-throttle and motor curves were last read at
        full_load = closed = motor_max = 0.0
        # The cell each look-up read last: the next one starts its search there.
        engine_cell = motor_limit_cell = soc_cell = 0
        efficiency_cell = gearbox_cell = fuel_cell = (0, 0)

        for k in range(speed_desired_mps.shape[0] - 1):
            v_des = speed_desired_mps[k]
            v_des_next = speed_desired_mps[k + 1]
            gear = transmission.gear_for_speed(v, upshift_speeds_mps)
            ratio = overall_ratios[gear] * final_drive_scale
            wheel_w = v / r
            input_w = wheel_w * ratio
            limit_w = max(input_w, launch)

            if limit_w != curves_at_w:  # unchanged at rest and while launching (at the launch speed)
                full_load, closed, engine_cell = engine.torque_curves(
                    limit_w, engine_speed_rad_s, engine_full_load_nm, engine_closed_throttle_nm,
                    p[P.ENGINE_MAX_SPEED_RAD_S], engine_cell)
                motor_max, motor_limit_cell = scaled_torque_limit(limit_w, motor_limit_speed_rad_s, motor_max_torque_nm,
                                                                  p, motor_limit_cell)
                curves_at_w = limit_w
            f_roll = vehicle.rolling_resistance(mass, g, p[P.ROLLING_RESISTANCE], grade[k])
            f_aero = vehicle.aerodynamic_drag(v, p[P.AIR_DENSITY_KG_M3], p[P.DRAG_COEFFICIENT], p[P.FRONTAL_AREA_M2])
            f_grade = vehicle.grade_force(mass, g, grade[k])

            # --- driver ----------------------------------------------------------------------
            capacity_nm = crank_capacity_nm(gear, full_load, motor_max, p)
            if driver_kind == DriverKind.FEEDFORWARD_PI:
                m_eff_guess = vehicle.effective_mass(mass, ratio, c0, c2, j_wheel, j_crank, r)
                throttle, brake, integral_m = drivers.feedforward_pi(
                    v_des, v_des_next, v, integral_m, dt_s, m_eff_guess, mass, f_roll + f_aero + f_grade,
                    capacity_nm * ratio / r, g, p[P.PROPORTIONAL_GAIN_PER_S], p[P.INTEGRAL_GAIN_PER_S2])
            else:
                throttle, brake = drivers.proportional(v_des, v, p[P.THROTTLE_GAIN_S_PER_M], p[P.BRAKE_GAIN_S_PER_M])
            brake_force_demand = brake * mass * g

            # --- power management -------------------------------------------------------------
            engine_warm = temperature >= p[P.WARM_FRACTION_OF_THERMOSTAT] * thermostat
            if strategy == StrategyKind.HONDA_IMA:
                if throttle > 0.0:
                    driveline_nm = throttle * capacity_nm
                else:
                    driveline_nm = -brake_force_demand * r / ratio
                engine_on, engine_nm, motor_nm, fills = honda_ima(throttle, driveline_nm, v, v_des, gear, full_load,
                                                                  closed, motor_max, soc, engine_warm, p)
                fills = fills and driveline_nm >= 0.0
                if engine_on and input_w < idle and throttle == 0.0 and soc > p[P.SOC_LOW] and engine_warm:
                    engine_on, engine_nm, motor_nm = False, 0.0, 0.0  # would only idle: stop instead
            else:
                engine_on, engine_nm, motor_nm, fills = thesis_rules(throttle, brake, v_des - v, v, v_des, gear,
                                                                     limit_w, full_load, closed, motor_max, p)
                if input_w < idle and throttle == 0.0:
                    engine_on = False  # thesis idle stop: below 900 rpm the engine stops
            floor = soc <= p[P.SOC_LOW] and accessory_w > 0.0
            if floor:
                engine_on = True  # battery at its floor: the engine runs so the generator carries the accessories
            if not engine_on:
                engine_nm, motor_nm = 0.0, 0.0

            # --- clutch -----------------------------------------------------------------------
            if not engine_on:
                clutch = Clutch.OPEN
                engine_w = 0.0
            elif throttle > 0.0 and input_w < launch:
                clutch = Clutch.SLIPPING  # launch: engine held at launch speed (SPEC.md §2.2)
                engine_w = launch
            elif input_w >= idle:
                clutch = Clutch.ENGAGED
                engine_w = input_w
            else:
                clutch = Clutch.OPEN  # idling with the clutch open: the engine can only drive the generator
                engine_w = idle
                engine_nm = 0.0
                motor_nm = min(motor_nm, 0.0)
            if floor and engine_w > 0.0:
                carry_nm = accessory_w / engine_w  # shaft torque of the accessory power, before losses
                carry_eta, efficiency_cell = scaled_efficiency(engine_w, -carry_nm, motor_speed_rad_s, motor_torque_nm,
                                                               motor_efficiency, p, efficiency_cell)
                motor_nm = min(motor_nm, -carry_nm / carry_eta)

            # --- limits -----------------------------------------------------------------------
            soc_cell, t_soc = cell_near(battery_soc, soc, soc_cell)
            voc = lerp(battery_open_circuit_v, soc_cell, t_soc)
            r_dis = lerp(battery_discharge_resistance_ohm, soc_cell, t_soc)
            r_chg = lerp(battery_charge_resistance_ohm, soc_cell, t_soc)
            motor_request = motor_nm
            if engine_w == limit_w:  # engaged above the launch speed, or slipping at it: curves read already
                t_max = motor_max
            else:
                t_max = scaled_torque_limit(engine_w, motor_limit_speed_rad_s, motor_max_torque_nm, p, 0)[0]
            motor_nm, limit, eta, efficiency_cell = limit_motor(
                motor_nm, engine_w, t_max, soc, accessory_w, voc, r_dis, r_chg, motor_speed_rad_s, motor_torque_nm,
                motor_efficiency, p, efficiency_cell)
            if clutch == Clutch.OPEN:
                engine_nm = -motor_nm  # idling engine drives the generator, nothing reaches the wheels
            elif fills:
                engine_nm += motor_request - motor_nm
            if engine_on and clutch != Clutch.OPEN:
                if engine_w == limit_w:
                    engine_full, engine_closed = full_load, closed
                else:
                    engine_full, engine_closed, _ = engine.torque_curves(
                        engine_w, engine_speed_rad_s, engine_full_load_nm, engine_closed_throttle_nm,
                        p[P.ENGINE_MAX_SPEED_RAD_S], 0)
                if engine_nm > engine_full:
                    engine_nm = engine_full
                    limit = Limit.ENGINE_TORQUE
                engine_nm = max(engine_nm, engine_closed)
            else:
                engine_closed = -np.inf
            if clutch == Clutch.SLIPPING and limit == Limit.NONE:
                limit = Limit.CLUTCH_SLIP

            # --- gearbox, brakes --------------------------------------------------------------
            input_nm = engine_nm + motor_nm if clutch != Clutch.OPEN else 0.0
            wheel_nm, gearbox_cell = wheel_output(input_nm, gear, ratio, wheel_w, gearbox_speed_rad_s,
                                                  gearbox_torque_nm, gearbox_loss_nm, gearbox_cell)
            if brake > 0.0 and motor_nm < 0.0 and -wheel_nm / r > brake_force_demand:
                # the powertrain alone brakes harder than asked: give back regeneration first
                give_back = min((-wheel_nm / r - brake_force_demand) * r / ratio, -motor_nm)
                motor_nm += give_back
                eta, efficiency_cell = scaled_efficiency(engine_w, motor_nm, motor_speed_rad_s, motor_torque_nm,
                                                         motor_efficiency, p, efficiency_cell)
                if clutch == Clutch.OPEN:
                    engine_nm = -motor_nm
                input_nm = engine_nm + motor_nm if clutch != Clutch.OPEN else 0.0
                wheel_nm, gearbox_cell = wheel_output(input_nm, gear, ratio, wheel_w, gearbox_speed_rad_s,
                                                      gearbox_torque_nm, gearbox_loss_nm, gearbox_cell)
            friction_n = max(brake_force_demand - max(-wheel_nm / r, 0.0), 0.0) if brake > 0.0 else 0.0
            if (brake > 0.0 and speed_desired_mps[k] > 0.0 and v < p[P.REGEN_MIN_SPEED_MPS]
                    and limit == Limit.NONE and motor_nm == 0.0):
                limit = Limit.REGEN_SPEED

            # --- vehicle ----------------------------------------------------------------------
            crank_inertia = j_crank if clutch == Clutch.ENGAGED else 0.0
            m_eff = vehicle.effective_mass(mass, ratio, c0, c2, j_wheel, crank_inertia, r)
            net_n = wheel_nm / r - friction_n - f_roll - f_aero - f_grade
            if v <= 0.0 and net_n <= 0.0:
                accel = 0.0  # at rest: brakes and static friction hold the car, no work is done
            else:
                accel = net_n * (1.0 / m_eff)  # the reciprocal can start before the force is known
            v_next = v + accel * dt_s
            if v_next < 0.0:
                # comes to rest within the step: the brakes (then the tyres) ease off to stop it at zero
                accel = -v / dt_s
                v_next = 0.0
                excess = m_eff * accel - net_n
                friction_n -= excess
                if friction_n < 0.0:
                    f_roll += friction_n
                    friction_n = 0.0
            v_mid = 0.5 * (v + v_next)

            # --- power flows at the step's mean speed -----------------------------------------
            wheel_w_mid = v_mid / r
            input_w_mid = wheel_w_mid * ratio
            if clutch == Clutch.ENGAGED:
                engine_w_mid = input_w_mid
            else:
                engine_w_mid = engine_w
            fuel_cut = clutch == Clutch.ENGAGED and engine_nm <= engine_closed
            fuel_g_s = 0.0
            cold_multiplier = 1.0
            if engine_on and not fuel_cut:
                fuel_g_s, fuel_cell = engine_fuel_rate(engine_w, engine_nm, fuel_speed_rad_s, fuel_torque_nm,
                                                       fuel_rate_g_s, fuel_cell)
                if thermal:
                    cold_multiplier = engine_thermal.cold_fuel_multiplier(
                        temperature, thermostat, p[P.COLD_EFFICIENCY_OFFSET_C], p[P.COLD_EFFICIENCY_LAG_K],
                        p[P.COLD_EFFICIENCY_MINIMUM])
                    totals[Tot.COLD_ENGINE_EXTRA_FUEL_G] += fuel_g_s * (cold_multiplier - 1.0) * dt_s
                    fuel_g_s *= cold_multiplier
            motor_elec_w = motor.electrical_power(motor_nm, engine_w_mid, eta)
            terminal_w = motor_elec_w + accessory_w
            r_now = r_dis if terminal_w > 0.0 else r_chg
            current_a = battery.current(terminal_w, voc, r_now)
            stored_a = current_a if current_a > 0.0 else coulombic * current_a
            chemical_w = voc * stored_a

            fuel_w = fuel_g_s * lhv
            engine_shaft_w = engine_nm * engine_w_mid
            motor_shaft_w = motor_nm * engine_w_mid
            wheel_power_w = wheel_nm * wheel_w_mid
            wheel_demand_w = (wheel_nm / r - friction_n) * v_mid
            braking = brake > 0.0

            totals[Tot.FUEL_G] += fuel_g_s * dt_s
            totals[Tot.FUEL_ENERGY_J] += fuel_w * dt_s
            totals[Tot.BATTERY_CHEMICAL_J] += chemical_w * dt_s
            totals[Tot.ENGINE_LOSS_J] += (fuel_w - engine_shaft_w) * dt_s
            totals[Tot.MOTOR_LOSS_J] += (motor_elec_w - motor_shaft_w) * dt_s
            totals[Tot.BATTERY_LOSS_J] += (chemical_w - terminal_w) * dt_s
            totals[Tot.ACCESSORY_J] += accessory_w * dt_s
            if clutch != Clutch.OPEN:
                totals[Tot.CLUTCH_LOSS_J] += input_nm * (engine_w_mid - input_w_mid) * dt_s
            totals[Tot.GEARBOX_LOSS_J] += (input_nm * input_w_mid - wheel_power_w) * dt_s
            totals[Tot.FRICTION_BRAKE_J] += friction_n * v_mid * dt_s
            totals[Tot.ROLLING_J] += f_roll * v_mid * dt_s
            totals[Tot.AERO_J] += f_aero * v_mid * dt_s
            totals[Tot.GRADE_J] += f_grade * v_mid * dt_s
            totals[Tot.ROTATING_INERTIA_J] += (m_eff - mass) * accel * v_mid * dt_s
            totals[Tot.KINETIC_CHANGE_J] += 0.5 * mass * (v_next * v_next - v * v)
            if motor_elec_w < 0.0:
                totals[Tot.REGEN_BRAKING_J if braking else Tot.CHARGE_ENGINE_J] -= motor_elec_w * dt_s
            else:
                totals[Tot.ASSIST_J] += motor_elec_w * dt_s
            if wheel_demand_w > 0.0:
                totals[Tot.WHEEL_POSITIVE_J] += wheel_demand_w * dt_s
            else:
                totals[Tot.WHEEL_BRAKING_J] -= wheel_demand_w * dt_s

            if not engine_on:
                mode = Mode.IDLE_STOP if v_mid == 0.0 else Mode.ENGINE_OFF
            elif clutch == Clutch.OPEN:
                mode = Mode.CHARGE if motor_nm < 0.0 else Mode.IDLE
            elif motor_nm > 0.0:
                mode = Mode.ASSIST
            elif motor_nm < 0.0:
                mode = Mode.REGEN if braking else Mode.CHARGE
            elif fuel_cut:
                mode = Mode.FUEL_CUT
            else:
                mode = Mode.ENGINE_ONLY
            totals[Tot.MODE_TIME_S + mode] += dt_s
            if engine_on:
                totals[Tot.ENGINE_ON_S] += dt_s

            if record:
                row = trace[k]
                row[Col.TIME_S] = k * dt_s
                row[Col.SPEED_DESIRED_MPS] = v_des
                row[Col.SPEED_MPS] = v
                row[Col.ACCELERATION_MPS2] = accel
                row[Col.DISTANCE_M] = distance
                row[Col.GRADE] = grade[k]
                row[Col.THROTTLE] = throttle
                row[Col.BRAKE] = brake
                row[Col.GEAR] = gear + 1
                row[Col.CLUTCH] = clutch.value
                row[Col.MODE] = mode.value
                row[Col.LIMIT] = limit.value
                row[Col.ENGINE_SPEED_RAD_S] = engine_w_mid
                row[Col.ENGINE_TORQUE_NM] = engine_nm
                row[Col.FUEL_RATE_G_S] = fuel_g_s
                row[Col.MOTOR_TORQUE_NM] = motor_nm
                row[Col.MOTOR_ELECTRICAL_POWER_W] = motor_elec_w
                row[Col.BATTERY_POWER_W] = terminal_w
                row[Col.BATTERY_CURRENT_A] = current_a
                row[Col.BATTERY_VOLTAGE_V] = voc - r_now * current_a
                row[Col.SOC] = soc
                row[Col.WHEEL_TORQUE_NM] = wheel_nm
                row[Col.FRICTION_BRAKE_FORCE_N] = friction_n
                row[Col.ROAD_LOAD_FORCE_N] = f_roll + f_aero + f_grade
                row[Col.ENGINE_TEMPERATURE_C] = temperature

            # --- advance ----------------------------------------------------------------------
            if thermal:
                share = engine_thermal.exhaust_fraction(engine_w_mid, fuel_low_w, fuel_high_w, exhaust_low,
                                                        exhaust_high)
                temperature = engine_thermal.temperature_step(temperature, fuel_w - engine_shaft_w, share, conductance,
                                                              heat_capacity, ambient, thermostat, dt_s)
            soc += battery.soc_rate(current_a, capacity_ah, coulombic) * dt_s
            distance += v_mid * dt_s
            v = v_next
            error = speed_desired_mps[k + 1] - v
            totals[Tot.SPEED_ERROR_MAX_MPS] = max(totals[Tot.SPEED_ERROR_MAX_MPS], abs(error))
            totals[Tot.SPEED_ERROR_SQUARED_S] += error * error * dt_s
            if v < band_low_mps[k + 1] or v > band_high_mps[k + 1]:
                totals[Tot.TIME_OUTSIDE_BAND_S] += dt_s
            totals[Tot.SOC_MIN] = min(totals[Tot.SOC_MIN], soc)
            totals[Tot.SOC_MAX] = max(totals[Tot.SOC_MAX], soc)

        totals[Tot.DISTANCE_M] = distance
        totals[Tot.SOC_END] = soc
        totals[Tot.ENGINE_TEMPERATURE_END_C] = temperature

    return drive


run = compile_loop(record=False)        # one run; ``trace`` is not written, any (1, N_COLUMNS) array will do
run_traced = compile_loop(record=True)  # one run and its trace, a row per step


@compiled_parallel
def run_variants(parameters: np.ndarray, maps, speed_desired_mps: np.ndarray, grade: np.ndarray,
                 band_low_mps: np.ndarray, band_high_mps: np.ndarray, dt_s: float, totals: np.ndarray,
                 no_trace: np.ndarray) -> None:
    """``run`` for each row of ``parameters`` (one vehicle variant each) into the same row of
    ``totals``; the rows are shared out among numba's threads. It lives here, beside ``run``,
    because numba's disk cache is keyed by the file of the compiled entry point: an edit to this
    file then recompiles both."""
    for i in prange(parameters.shape[0]):
        run(parameters[i], maps, speed_desired_mps, grade, band_low_mps, band_high_mps, dt_s, totals[i], no_trace)
