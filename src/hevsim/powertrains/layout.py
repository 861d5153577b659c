"""The contract between the vehicle loader and the compiled time loop.

The loop takes its scalar parameters as one float64 vector (so a batch of variants is a matrix,
one row each) indexed by ``P``, and its tables as a ``Maps`` tuple of arrays. It writes the
per-step trace into columns indexed by ``Col`` and the run totals into slots indexed by ``Tot``.
Every name carries its unit. Choices of model are small integers, named by the enums below.
"""

from __future__ import annotations

from enum import IntEnum
from typing import NamedTuple

import numpy as np


class DriverKind(IntEnum):
    PROPORTIONAL = 0
    FEEDFORWARD_PI = 1


class StrategyKind(IntEnum):
    THESIS_RULES = 0
    HONDA_IMA = 1


class Mode(IntEnum):
    """What the power management did in a step (recorded in the trace)."""

    IDLE_STOP = 0      # vehicle at rest, engine stopped
    ENGINE_OFF = 1     # vehicle moving, engine stopped and declutched
    IDLE = 2           # engine idling, clutch open
    ENGINE_ONLY = 3    # engine drives, motor idle
    ASSIST = 4         # motor adds torque
    CHARGE = 5         # engine drives the generator to charge the battery
    REGEN = 6          # braking through the generator
    FUEL_CUT = 7       # engine motored by the wheels with the fuel cut, no regeneration


class Limit(IntEnum):
    """Which limit bound the powertrain in a step, if any (recorded in the trace)."""

    NONE = 0
    ENGINE_TORQUE = 1
    MOTOR_TORQUE = 2
    BATTERY_POWER = 3
    SOC_LOW = 4
    SOC_HIGH = 5
    CLUTCH_SLIP = 6
    REGEN_SPEED = 7


class Clutch(IntEnum):
    OPEN = 0
    SLIPPING = 1
    ENGAGED = 2


class P(IntEnum):
    """Scalar parameters, SI."""

    MASS_KG = 0
    GRAVITY_M_S2 = 1
    AIR_DENSITY_KG_M3 = 2
    DRAG_COEFFICIENT = 3
    FRONTAL_AREA_M2 = 4
    ROLLING_RESISTANCE = 5
    WHEEL_RADIUS_M = 6
    WHEEL_INERTIA_KG_M2 = 7
    MASS_FACTOR_CONSTANT = 8
    MASS_FACTOR_PER_RATIO_SQ = 9
    ENGINE_IDLE_SPEED_RAD_S = 10
    ENGINE_LAUNCH_SPEED_RAD_S = 11
    ENGINE_MAX_SPEED_RAD_S = 12
    CRANK_INERTIA_KG_M2 = 13
    FUEL_LHV_J_PER_G = 14
    BATTERY_CAPACITY_AH = 15
    BATTERY_COULOMBIC_EFFICIENCY = 16
    BATTERY_MIN_VOLTAGE_V = 17
    BATTERY_MAX_VOLTAGE_V = 18
    SOC_INITIAL = 19
    ACCESSORY_LOAD_W = 20
    DRIVER_KIND = 21
    THROTTLE_GAIN_S_PER_M = 22
    BRAKE_GAIN_S_PER_M = 23
    PROPORTIONAL_GAIN_PER_S = 24
    INTEGRAL_GAIN_PER_S2 = 25
    STRATEGY_KIND = 26
    SOC_LOW = 27
    SOC_HIGH = 28
    ENGINE_RATED_POWER_W = 29
    MOTOR_RATED_POWER_W = 30
    ASSIST_MIN_THROTTLE = 31
    REGEN_MIN_SPEED_MPS = 32
    REGEN_MIN_BRAKE = 33
    ASSIST_TORQUE_THRESHOLD_NM = 34
    ASSIST_MIN_FRACTION = 35
    ASSIST_SLOPE = 36
    ASSIST_MAX_FRACTION = 37
    REGEN_TORQUE_THRESHOLD_NM = 38
    REGEN_SLOPE = 39
    REGEN_MAX_FRACTION = 40
    ENGINE_OFF_BELOW_SPEED_MPS = 41
    CHARGE_BELOW_SOC = 42
    CHARGE_TORQUE_PER_SOC_NM = 43
    THERMAL_MODEL = 44                  # 1: engine warm-up modelled; 0: always warm
    ENGINE_HEAT_CAPACITY_J_PER_K = 45
    ENGINE_CONDUCTANCE_W_PER_K = 46
    EXHAUST_FRACTION_AT_LOW_SPEED = 47
    EXHAUST_FRACTION_AT_HIGH_SPEED = 48
    THERMOSTAT_C = 49
    WARM_FRACTION_OF_THERMOSTAT = 50
    COLD_EFFICIENCY_OFFSET_C = 51
    COLD_EFFICIENCY_LAG_K = 52
    COLD_EFFICIENCY_MINIMUM = 53
    AMBIENT_C = 54
    ENGINE_TEMPERATURE_INITIAL_C = 55
    FINAL_DRIVE_SCALE = 56              # final drive over the one in Maps.overall_ratios (a batch varies it)
    MOTOR_TORQUE_SCALE = 57             # the motor's torque limits and its map's torque axis, scaled


N_PARAMETERS = len(P)


class Maps(NamedTuple):
    """Tables, SI; 2-D tables have rows along the first grid. A grid is two rows, as
    ``components.interpolation.grid`` makes it: the strictly increasing knots (``grid[0]``),
    then the reciprocal of each cell's width."""

    engine_speed_rad_s: np.ndarray          # grid of the two torque curves
    engine_full_load_nm: np.ndarray
    engine_closed_throttle_nm: np.ndarray
    fuel_speed_rad_s: np.ndarray            # grid
    fuel_torque_nm: np.ndarray              # grid
    fuel_rate_g_s: np.ndarray               # [speed, torque]
    motor_limit_speed_rad_s: np.ndarray     # grid
    motor_max_torque_nm: np.ndarray
    motor_speed_rad_s: np.ndarray           # grid of the efficiency map
    motor_torque_nm: np.ndarray             # grid of the efficiency map
    motor_efficiency: np.ndarray            # [speed, torque]
    battery_soc: np.ndarray                 # grid of the three battery curves
    battery_open_circuit_v: np.ndarray
    battery_discharge_resistance_ohm: np.ndarray
    battery_charge_resistance_ohm: np.ndarray
    overall_ratios: np.ndarray              # gear × final drive, one per gear
    upshift_speeds_mps: np.ndarray          # len(overall_ratios) − 1
    gearbox_speed_rad_s: np.ndarray         # grid, wheel-side speed
    gearbox_torque_nm: np.ndarray           # grid, wheel-side torque
    gearbox_loss_nm: np.ndarray             # [gear, speed, torque], wheel side


class Col(IntEnum):
    """Trace columns; the DataFrame uses the lower-case names."""

    TIME_S = 0
    SPEED_DESIRED_MPS = 1
    SPEED_MPS = 2
    ACCELERATION_MPS2 = 3
    DISTANCE_M = 4
    GRADE = 5
    THROTTLE = 6
    BRAKE = 7
    GEAR = 8
    CLUTCH = 9
    MODE = 10
    LIMIT = 11
    ENGINE_SPEED_RAD_S = 12
    ENGINE_TORQUE_NM = 13
    FUEL_RATE_G_S = 14
    MOTOR_TORQUE_NM = 15
    MOTOR_ELECTRICAL_POWER_W = 16
    BATTERY_POWER_W = 17
    BATTERY_CURRENT_A = 18
    BATTERY_VOLTAGE_V = 19
    SOC = 20
    WHEEL_TORQUE_NM = 21
    FRICTION_BRAKE_FORCE_N = 22
    ROAD_LOAD_FORCE_N = 23
    ENGINE_TEMPERATURE_C = 24


N_COLUMNS = len(Col)


class Tot(IntEnum):
    """Run totals: energies in J (battery energies at its terminals), fuel in g, time in s."""

    FUEL_G = 0
    DISTANCE_M = 1
    FUEL_ENERGY_J = 2
    BATTERY_CHEMICAL_J = 3          # drawn from storage (negative when stored)
    ENGINE_LOSS_J = 4
    MOTOR_LOSS_J = 5
    BATTERY_LOSS_J = 6
    ACCESSORY_J = 7
    CLUTCH_LOSS_J = 8
    GEARBOX_LOSS_J = 9
    FRICTION_BRAKE_J = 10
    ROLLING_J = 11
    AERO_J = 12
    GRADE_J = 13
    ROTATING_INERTIA_J = 14
    KINETIC_CHANGE_J = 15
    REGEN_BRAKING_J = 16             # into the battery from braking
    CHARGE_ENGINE_J = 17             # into the battery from the engine
    ASSIST_J = 18                    # out of the battery into the motor
    WHEEL_POSITIVE_J = 19
    WHEEL_BRAKING_J = 20
    SPEED_ERROR_MAX_MPS = 21
    SPEED_ERROR_SQUARED_S = 22       # ∫ Δv² dt, m²/s
    TIME_OUTSIDE_BAND_S = 23
    SOC_MIN = 24
    SOC_MAX = 25
    SOC_END = 26
    ENGINE_ON_S = 27
    ENGINE_TEMPERATURE_END_C = 28
    COLD_ENGINE_EXTRA_FUEL_G = 29    # fuel burnt above the warm map because the engine was cold
    MODE_TIME_S = 30                 # first of len(Mode) slots


N_TOTALS = Tot.MODE_TIME_S + len(Mode)
