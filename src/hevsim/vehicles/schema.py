"""The vehicle file: a typed tree of components whose every key names its unit.

``powertrain.kind`` says which topology the file describes, and so which components it must
have and may not have (``SPECS``). Unknown keys are rejected (a misspelt key must never be
silently ignored) and every number is range-checked. Model choices are tagged unions:
``engine.model``, ``machine.model``, ``battery.model``, ``transmission.model`` and
``control.strategy`` pick the variant, and each variant has only its own keys. There is no
driver section: every car follows the trace the same way (``powertrains/loop.py``).
"""

from __future__ import annotations

from itertools import pairwise
from typing import Annotated, ClassVar, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from ..units import MPS_PER_MPH, N_PER_LBF, polynomial_in_si

Fraction = Annotated[float, Field(ge=0.0, le=1.0)]
# A strategy's thresholds, no larger than a road car meets (a larger one is a wrong unit): speeds
# up to 150 m/s (``limits.MAX_SPEED_MPS``), torques up to 1e5 N·m (as the tables'), powers up to
# 2 MW (as the engines').
SpeedMps = Annotated[float, Field(ge=0.0, le=150.0)]
SpeedKmh = Annotated[float, Field(ge=0.0, le=540.0)]
SpeedMph = Annotated[float, Field(ge=0.0, le=335.0)]
TorqueNm = Annotated[float, Field(ge=0.0, le=1e5)]
PowerW = Annotated[float, Field(ge=0.0, le=2e6)]
# A curve's knots may end far beyond, as a flat extension (ADVISOR's 1,000 mph, 447 m/s).
CurveSpeedMps = Annotated[float, Field(ge=0.0, le=1000.0)]
# Rotating inertias, kg·m²: a car's engine flywheel is about 0.1, a traction motor's rotor 0.05,
# a wheel 1; ten times the largest of a kind is a wrong unit. A rotor is held to twice the largest
# shipped (the Insight's 0.0507): the power split spins its MG1 at the engine's speed rate, and a
# rotor of 0.2 kg·m² already draws more spin power than the Prius pack's SOC window allows (its
# SOC fell to 0.397 on US06, below the hard floor of 0.4), which the model does not yet limit.
EngineInertia = Annotated[float, Field(ge=0.0, le=5.0)]
RotorInertia = Annotated[float, Field(ge=0.0, le=0.1)]
WheelsInertia = Annotated[float, Field(ge=0.0, le=100.0)]  # all the wheels together


# A value this close to zero (but not zero) is an underflow or a typo: 2.2e-307 mph as a regen
# threshold made the fuel NaN.
VANISHING = 1e-100


class Strict(BaseModel):
    # strict: "1000" or true is not a mass; allow_inf_nan=False: nor is Infinity (which
    # Python's json module reads).
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    @field_validator("*", mode="after")
    @classmethod
    def _not_vanishing(cls, value):
        if isinstance(value, float) and 0.0 < abs(value) < VANISHING:
            raise ValueError(f"0 or a number of magnitude at least {VANISHING:g}")
        return value


class CoastDownCoefficients(Strict):
    """Road load on the level F = a + b·v + c·v² (SAE J2263), in the units its ``units`` names."""

    FORCE_UNIT_N: ClassVar[float]
    SPEED_UNIT_MPS: ClassVar[float]
    KEYS: ClassVar[tuple[str, str, str]]  # a, b, c

    def coefficients(self) -> tuple[float, ...]:
        """(a, b, c) as the file gives them."""
        return tuple(getattr(self, key) for key in self.KEYS)

    def in_si(self) -> tuple[float, ...]:
        """(A N, B N/(m/s), C N/(m/s)²)."""
        return polynomial_in_si(self.coefficients(), self.FORCE_UNIT_N, self.SPEED_UNIT_MPS)


class CoastDownSI(CoastDownCoefficients):
    """F in N, v in m/s. A car's a is about 150 N, b 0 to 5, c 0.3 to 0.6 (C_d·A_front = 2c/ρ,
    0.5 to 1 m²); a 40 t truck's a about 2,500 N, c about 4. c of at least 0.1 (0.17 m², below
    any road car's) refuses a car's lbf/mph² (0.015 to 0.03) given as N/(m/s)²."""

    FORCE_UNIT_N, SPEED_UNIT_MPS, KEYS = 1.0, 1.0, ("a_n", "b_n_per_mps", "c_n_per_mps2")
    units: Literal["si"]
    a_n: Annotated[float, Field(gt=0.0, le=10_000.0)]
    b_n_per_mps: Annotated[float, Field(ge=0.0, le=200.0)]
    c_n_per_mps2: Annotated[float, Field(ge=0.1, le=10.0)]


class CoastDownLbfMph(CoastDownCoefficients):
    """F in lbf, v in mph: the EPA Test Car List's target coefficients. A car's a is about 30 lbf,
    b 0 to 0.5 lbf/mph, c 0.015 to 0.03 lbf/mph²; a pickup's c about 0.05. c from 0.0045 to 0.25
    (0.1 to 5.6 N/(m/s)²) refuses a car's N/(m/s)² (0.3 to 0.6) given as lbf/mph²."""

    FORCE_UNIT_N, SPEED_UNIT_MPS, KEYS = N_PER_LBF, MPS_PER_MPH, ("a_lbf", "b_lbf_per_mph", "c_lbf_per_mph2")
    units: Literal["lbf_mph"]
    a_lbf: Annotated[float, Field(gt=0.0, le=2_000.0)]
    b_lbf_per_mph: Annotated[float, Field(ge=0.0, le=20.0)]
    c_lbf_per_mph2: Annotated[float, Field(ge=0.0045, le=0.25)]


CoastDown = Annotated[CoastDownSI | CoastDownLbfMph, Field(discriminator="units")]
PHYSICAL_ROAD_LOAD = ("rolling_resistance_coefficient", "drag_coefficient", "frontal_area_m2")
AXLE_LOSS = ("axle_loss_torque_nm", "axle_loss_torque_per_kg_nm")


class Chassis(Strict):
    """The body on its wheels. Road load is given one of two ways: physically (the three keys of
    ``PHYSICAL_ROAD_LOAD``) or as ``coast_down`` coefficients, measured on the road in neutral
    (40 CFR 1066.301–1066.315), which take in tyres, aerodynamics, brake drag, wheel bearings and
    the driveline downstream of neutral; hevsim's driveline losses come on top of either. The
    physical form may add the axle's bearing and brake drag, a torque T₀ + k·M at the wheels
    (``axle_loss_torque_nm``, ``axle_loss_torque_per_kg_nm``: ADVISOR's wheel files); a coast-down
    has it in its A already."""

    mass_kg: Annotated[float, Field(gt=100.0, le=50_000.0)]
    rolling_resistance_coefficient: Annotated[float | None, Field(gt=0.0, le=0.05)] = None
    # ADVISOR gives 1.6 N·m and 0.004 N·m/kg; the bounds let a truck's axles reach about 1 % of its weight as a force
    axle_loss_torque_nm: Annotated[float, Field(ge=0.0, le=100.0)] = 0.0
    axle_loss_torque_per_kg_nm: Annotated[float, Field(ge=0.0, le=0.05)] = 0.0
    drag_coefficient: Annotated[float | None, Field(gt=0.0, le=2.0)] = None
    frontal_area_m2: Annotated[float | None, Field(gt=0.0, le=20.0)] = None
    coast_down: CoastDown | None = None
    wheel_radius_m: Annotated[float, Field(gt=0.1, le=1.5)]
    wheel_inertia_kg_m2: WheelsInertia = 0.0
    mass_factor_constant: Annotated[float, Field(ge=0.0, le=1.0)] = 0.0
    mass_factor_per_ratio_squared: Annotated[float, Field(ge=0.0, le=0.1)] = 0.0
    air_density_kg_m3: Annotated[float, Field(gt=0.5, le=1.5)] = 1.2
    gravity_m_s2: Annotated[float, Field(gt=9.7, le=9.9)] = 9.81

    @model_validator(mode="after")
    def _one_road_load(self) -> Chassis:
        given = [name for name in PHYSICAL_ROAD_LOAD if getattr(self, name) is not None]
        if self.coast_down is not None and given:
            raise ValueError(f"chassis.coast_down: either coast_down or {', '.join(PHYSICAL_ROAD_LOAD)}, not both "
                             f"(the file has {given[0]} too)")
        drag = next((name for name in AXLE_LOSS if getattr(self, name) > 0.0), None)
        if self.coast_down is not None and drag:
            raise ValueError(f"chassis.{drag}: no axle loss beside coast_down, whose A includes the axle's drag (0, "
                             "or the road load as rolling_resistance_coefficient, drag_coefficient, frontal_area_m2)")
        if self.coast_down is None and len(given) < len(PHYSICAL_ROAD_LOAD):
            missing = next(name for name in PHYSICAL_ROAD_LOAD if name not in given)
            raise ValueError(f"chassis.{missing}: this key (it is required), or the road load as "
                             "coast_down instead of " + ", ".join(PHYSICAL_ROAD_LOAD))
        return self


class EngineThermal(Strict):
    """Lumped warm-up model (components/engine_thermal.py) and the cold-engine fuel penalty."""

    heat_capacity_j_per_k: Annotated[float, Field(gt=1_000.0, le=5_000_000.0)]
    conductance_to_ambient_w_per_k: Annotated[float, Field(gt=0.0, le=10_000.0)]
    exhaust_fraction_of_waste_heat_at_low_speed: Fraction
    exhaust_fraction_of_waste_heat_at_high_speed: Fraction
    thermostat_c: Annotated[float, Field(gt=40.0, le=130.0)]
    cold_efficiency_offset_c: Annotated[float, Field(ge=-60.0, le=60.0)] = 0.0
    cold_efficiency_lag_k: Annotated[float, Field(ge=1.0, le=500.0)] = 25.0
    cold_efficiency_minimum: Annotated[float, Field(gt=0.0, le=1.0)] = 0.2


class Engine(Strict):
    torque_curves_file: str
    fuel_map_file: str
    idle_speed_rad_s: Annotated[float, Field(gt=10.0, le=300.0)]
    launch_speed_rad_s: Annotated[float, Field(gt=10.0, le=400.0)]
    max_speed_rad_s: Annotated[float, Field(gt=100.0, le=1500.0)]
    inertia_kg_m2: EngineInertia = 0.0
    fuel_lhv_j_per_g: Annotated[float, Field(gt=10_000.0, le=60_000.0)] = 42_600.0
    fuel_density_g_per_l: Annotated[float, Field(gt=500.0, le=1000.0)] = 749.0
    # How fast the engine revs up (declutched, launching, being cranked): a hevsim choice that
    # spreads the flywheel's ½·J·Δω² over a few tenths of a second, as a driver or a starter does.
    rev_rate_rad_s2: Annotated[float, Field(ge=10.0, le=10_000.0)] = 500.0  # below 10: a rev-up of minutes
    thermal: EngineThermal | None = None

    @model_validator(mode="after")
    def _launch_not_below_idle(self) -> Engine:
        if self.launch_speed_rad_s < self.idle_speed_rad_s:
            raise ValueError("launch_speed_rad_s must be at least idle_speed_rad_s")
        if self.max_speed_rad_s <= self.launch_speed_rad_s:
            raise ValueError("max_speed_rad_s (the governed speed) must exceed launch_speed_rad_s")
        return self


class Motor(Strict):
    torque_limits_file: str
    efficiency_map_file: str
    rotor_inertia_kg_m2: RotorInertia = 0.0
    # A larger or smaller machine: its torque limits scaled, its efficiency map read at the same
    # fraction of its torque (ADVISOR's mc_trq_scale). 1 is the machine of the tables.
    torque_scale: Annotated[float, Field(ge=0.1, le=10.0)] = 1.0


# 0.05 Ah, 1/130 of the Insight's pack: far below any traction battery, and the smallest whose
# SOC the battery's per-step limits are tested to hold in its window (test_soc_window.py).
BatteryCapacity = Annotated[float, Field(ge=0.05, le=2000.0)]


class ConstantVoltageBattery(Strict):
    """The thesis's battery: a fixed voltage, no resistance, SOC = energy / (capacity·voltage)."""

    model: Literal["constant_voltage"]
    voltage_v: Annotated[float, Field(gt=1.0, le=1500.0)]
    capacity_ah: BatteryCapacity
    soc_initial: Fraction


class InternalResistanceBattery(Strict):
    """Voc(SOC) behind R(SOC), separate for charge and discharge, per module × modules in series."""

    model: Literal["internal_resistance"]
    table_file: str
    modules_in_series: Annotated[int, Field(ge=1, le=1000)]
    capacity_ah: BatteryCapacity
    coulombic_efficiency: Annotated[float, Field(gt=0.5, le=1.0)]
    min_voltage_v: Annotated[float, Field(gt=1.0, le=2000.0)]
    max_voltage_v: Annotated[float, Field(gt=1.0, le=2000.0)]
    soc_initial: Fraction

    @model_validator(mode="after")
    def _window(self) -> InternalResistanceBattery:
        if self.max_voltage_v <= self.min_voltage_v:
            raise ValueError("max_voltage_v must exceed min_voltage_v")
        return self


Battery = Annotated[ConstantVoltageBattery | InternalResistanceBattery, Field(discriminator="model")]


class Transmission(Strict):
    gear_ratios: Annotated[list[Annotated[float, Field(gt=0.1, le=30.0)]], Field(min_length=1, max_length=12)]
    final_drive_ratio: Annotated[float, Field(gt=0.5, le=10.0)]
    upshift_speeds_kmh: list[Annotated[float, Field(ge=1.0, le=300.0)]]  # below 1 km/h: a wrong unit
    # Gear k+1 → k below the k-th speed, each at most the upshift speed (the gap: the schedule's
    # hysteresis); absent, where the engine in the higher gear falls to its launch speed.
    downshift_speeds_kmh: list[Annotated[float, Field(ge=1.0, le=300.0)]] | None = None
    efficiency: Annotated[float, Field(gt=0.5, le=1.0)] | None = None
    efficiency_map_file: str | None = None
    # The shortest time a driver stays in a gear before shifting again (a hevsim choice).
    min_time_in_gear_s: Annotated[float, Field(ge=0.0, le=10.0)] = 1.0

    @model_validator(mode="after")
    def _consistent(self) -> Transmission:
        if len(self.upshift_speeds_kmh) != len(self.gear_ratios) - 1:
            raise ValueError(f"upshift_speeds_kmh must give one speed per gear change, {len(self.gear_ratios) - 1} "
                             f"for {len(self.gear_ratios)} gear_ratios (it gives {len(self.upshift_speeds_kmh)})")
        if any(b <= a for a, b in pairwise(self.upshift_speeds_kmh)):
            raise ValueError("upshift_speeds_kmh must increase")
        if any(b >= a for a, b in pairwise(self.gear_ratios)):  # the schedule shifts up into a lower ratio
            raise ValueError("gear_ratios must decrease from first gear to top")
        down = self.downshift_speeds_kmh
        if down is not None and len(down) != len(self.upshift_speeds_kmh):
            raise ValueError(f"downshift_speeds_kmh must give one speed per gear change, "
                             f"{len(self.upshift_speeds_kmh)} as upshift_speeds_kmh (it gives {len(down)})")
        if down is not None and any(d > u for d, u in zip(down, self.upshift_speeds_kmh)):
            raise ValueError("downshift_speeds_kmh must not exceed the upshift speeds")
        if down is not None and any(b <= a for a, b in pairwise(down)):
            raise ValueError("downshift_speeds_kmh must increase")
        if (self.efficiency is None) == (self.efficiency_map_file is None):
            raise ValueError("give exactly one of efficiency and efficiency_map_file")
        return self


class Accessory(Strict):
    electrical_load_w: Annotated[float, Field(ge=0.0, le=20_000.0)]
    # Driven by the engine's belt (the air conditioning's compressor): on the crank while it turns.
    mechanical_load_w: Annotated[float, Field(ge=0.0, le=20_000.0)] = 0.0


class SocWindow(Strict):
    soc_low: Fraction
    soc_high: Fraction
    # Once switched, the engine stays on (off) at least this long, unless it must run.
    engine_min_on_s: Annotated[float, Field(ge=0.0, le=600.0)]
    engine_min_off_s: Annotated[float, Field(ge=0.0, le=600.0)]

    @model_validator(mode="after")
    def _ordered(self) -> SocWindow:
        if self.soc_high <= self.soc_low:
            raise ValueError("soc_high must exceed soc_low")
        return self


class ThesisRules(SocWindow):
    """The thesis's power-management controller (its §4.3), with its thresholds as parameters."""

    strategy: Literal["thesis_rules"]
    engine_rated_power_w: Annotated[float, Field(ge=1_000.0, le=2_000_000.0)]
    motor_rated_power_w: Annotated[float, Field(ge=100.0, le=2_000_000.0)]
    assist_min_throttle: Fraction
    regen_min_speed_kmh: SpeedKmh
    regen_min_brake: Fraction


class HondaIMA(SocWindow):
    """Honda's IMA torque split, as fitted by ADVISOR (PTC_INSIGHT)."""

    strategy: Literal["honda_ima"]
    assist_driveline_torque_threshold_nm: TorqueNm
    assist_min_fraction_of_motor_torque: Fraction
    assist_slope: Fraction
    assist_max_fraction_of_motor_torque: Fraction
    regen_driveline_torque_threshold_nm: Annotated[float, Field(ge=-1e5, le=0.0)]
    regen_slope: Fraction
    regen_max_fraction_of_motor_torque: Fraction
    regen_min_speed_mph: SpeedMph
    engine_off_below_speed_mps: SpeedMps
    charge_below_soc: Fraction
    charge_torque_per_soc_nm: TorqueNm
    engine_warm_fraction_of_thermostat: Fraction = 0.0
    # Full assist where the driveline asks more than this share of the engine's full-load torque.
    full_assist_above_engine_load: Fraction = 1.0
    # Light assist only while the wheels ask this much more than the flat road's steady load, per
    # kg (accelerating or climbing); a large negative value gives ADVISOR's torque-only rule.
    assist_min_acceleration_mps2: Annotated[float, Field(ge=-1e3, le=10.0)] = 0.1
    # The climate control's mode: in "auto" it keeps the engine running for its compressor (no
    # idle stop); "econ" or "off" let the engine stop.
    climate_control: Literal["off", "econ", "auto"] = "off"


Control = Annotated[ThesisRules | HondaIMA, Field(discriminator="strategy")]


class Powertrain(Strict):
    kind: Literal["ima_parallel", "conventional", "bev", "series", "power_split"]


class VehicleBase(Strict):
    name: str
    description: str = ""
    sources: list[str] = []
    powertrain: Powertrain
    chassis: Chassis

    @field_validator("name")
    @classmethod
    def _one_line(cls, name: str) -> str:
        """The name a run's results are reported under: a blank one names nothing (a batch had
        "wrote 2 variants of  on nycc"), one over lines breaks the one-line tables."""
        if not name.strip() or "\n" in name or "\r" in name:
            raise ValueError("a name of one line that is not blank")
        return name


class VehicleSpec(VehicleBase):
    """The IMA parallel hybrid (``powertrain.kind`` = ``ima_parallel``)."""

    engine: Engine
    motor: Motor
    battery: Battery
    transmission: Transmission
    accessory: Accessory
    control: Control


# --- conventional -----------------------------------------------------------------------------

class FuelMapEngine(Engine):
    """An engine on its measured fuel map (speed × torque), with its torque curves."""

    model: Literal["fuel_map"]


class EfficiencyCurveEngine(Strict):
    """An engine described by its efficiency against output power alone (NREL FASTSim)."""

    model: Literal["efficiency_curve"]
    efficiency_file: str
    max_power_w: Annotated[float, Field(gt=1_000.0, le=2_000_000.0)]
    fuel_lhv_j_per_g: Annotated[float, Field(gt=10_000.0, le=60_000.0)] = 42_600.0
    fuel_density_g_per_l: Annotated[float, Field(gt=500.0, le=1000.0)] = 749.0
    thermal: EngineThermal | None = None


ConventionalEngine = Annotated[FuelMapEngine | EfficiencyCurveEngine, Field(discriminator="model")]


class ManualTransmission(Transmission):
    model: Literal["manual"]


class LumpedTransmission(Strict):
    """One constant efficiency for the whole drivetrain, no gears (NREL FASTSim's ``trans_eff``)."""

    model: Literal["lumped"]
    efficiency: Annotated[float, Field(gt=0.5, le=1.0)]


ConventionalTransmission = Annotated[ManualTransmission | LumpedTransmission, Field(discriminator="model")]


class MechanicalAccessory(Strict):
    mechanical_load_w: Annotated[float, Field(ge=0.0, le=20_000.0)]


class ShiftSchedule(Strict):
    strategy: Literal["shift_schedule"]


class ConventionalSpec(VehicleBase):
    """A conventional car (``powertrain.kind`` = ``conventional``): no motor, no traction battery."""

    engine: ConventionalEngine
    transmission: ConventionalTransmission
    accessory: MechanicalAccessory
    control: ShiftSchedule = ShiftSchedule(strategy="shift_schedule")

    @model_validator(mode="after")
    def _engine_fits_drivetrain(self) -> ConventionalSpec:
        if isinstance(self.engine, EfficiencyCurveEngine) != isinstance(self.transmission, LumpedTransmission):
            raise ValueError(f"transmission.model: {'lumped' if isinstance(self.engine, EfficiencyCurveEngine) else 'manual'}"
                             f" with an {self.engine.model} engine (an efficiency_curve engine has no speed for "
                             "gears, a fuel_map engine needs them)")
        return self


# --- battery-electric -------------------------------------------------------------------------

class MapMachine(Strict):
    """An electric machine on its efficiency map (speed × torque) with its torque curve."""

    model: Literal["map"]
    torque_limits_file: str
    efficiency_map_file: str
    rotor_inertia_kg_m2: RotorInertia = 0.0
    torque_scale: Annotated[float, Field(ge=0.1, le=10.0)] = 1.0


class PowerCurveMachine(Strict):
    """An electric machine described by its efficiency against |shaft power| alone (NREL FASTSim)."""

    model: Literal["power_curve"]
    efficiency_file: str
    max_power_w: Annotated[float, Field(gt=100.0, le=2_000_000.0)]
    # below its base speed the shaft power is at most T_max·ω (FASTSim's records have no such limit)
    max_torque_nm: Annotated[float, Field(gt=1.0, le=100_000.0)] | None = None
    rotor_inertia_kg_m2: RotorInertia = 0.0


Machine = Annotated[MapMachine | PowerCurveMachine, Field(discriminator="model")]


class TractionWindow(Strict):
    max_power_w: Annotated[float, Field(gt=100.0, le=5_000_000.0)]
    soc_min: Fraction
    soc_max: Fraction

    @model_validator(mode="after")
    def _ordered(self) -> TractionWindow:
        if self.soc_max <= self.soc_min:
            raise ValueError("soc_max must exceed soc_min")
        return self


class ConstantEfficiencyBattery(TractionWindow):
    """Energy in, energy out, one constant efficiency each way (NREL FASTSim 3)."""

    model: Literal["constant_efficiency"]
    capacity_kwh: Annotated[float, Field(ge=0.1, le=1000.0)]  # 1/300 of the Leaf's; road BEVs carry 6 kWh up
    efficiency_one_way: Annotated[float, Field(gt=0.5, le=1.0)]
    soc_initial: Fraction

    @model_validator(mode="after")
    def _starts_in_window(self) -> ConstantEfficiencyBattery:
        return starts_in_window(self)


def starts_in_window(battery):
    """A BEV's battery starts inside its window: nothing would bring it back (a hybrid's
    strategy does, so a hybrid may start anywhere)."""
    if not battery.soc_min <= battery.soc_initial <= battery.soc_max:
        raise ValueError(f"battery.soc_initial: a state of charge between soc_min and soc_max ({battery.soc_min:g} "
                         f"to {battery.soc_max:g}), got {battery.soc_initial!r}")
    return battery


class TractionInternalResistanceBattery(InternalResistanceBattery, TractionWindow):
    @model_validator(mode="after")
    def _starts_in_window(self) -> TractionInternalResistanceBattery:
        return starts_in_window(self)


TractionBattery = Annotated[ConstantEfficiencyBattery | TractionInternalResistanceBattery,
                            Field(discriminator="model")]


class Reduction(Strict):
    ratio: Annotated[float, Field(gt=0.5, le=30.0)]
    efficiency: Annotated[float, Field(gt=0.5, le=1.0)]


class BrakeBlending(Strict):
    """s = s_max/(1 + a·exp(−b·(v_mph + 1))): FASTSim's share of braking regenerated."""

    regen_max_share: Fraction
    regen_fade_a: Annotated[float, Field(ge=0.0, le=1e6)] = 500.0
    regen_fade_b_per_mph: Annotated[float, Field(ge=0.0, le=10.0)] = 0.99


class ElectricalAccessory(Strict):
    electrical_load_w: Annotated[float, Field(ge=0.0, le=20_000.0)]


class Charger(Strict):
    """Wall (AC) energy to battery-terminal energy when recharging."""

    efficiency: Annotated[float, Field(gt=0.3, le=1.0)]


class BevSpec(VehicleBase):
    """A battery-electric car (``powertrain.kind`` = ``bev``): one machine, a single reduction."""

    machine: Machine
    battery: TractionBattery
    reduction: Reduction
    brakes: BrakeBlending
    accessory: ElectricalAccessory
    charger: Charger


# --- series hybrid ----------------------------------------------------------------------------

class GensetEngine(Strict):
    """An engine that drives only a generator, on its measured fuel map and torque curves; it runs on
    its best-efficiency line, computed from the map when the file is loaded."""

    model: Literal["fuel_map"]
    torque_curves_file: str
    fuel_map_file: str
    max_speed_rad_s: Annotated[float, Field(gt=100.0, le=1500.0)]
    # The speed the generator spins a start up to before the engine fires, and how fast.
    crank_speed_rad_s: Annotated[float, Field(gt=10.0, le=400.0)]
    rev_rate_rad_s2: Annotated[float, Field(ge=10.0, le=10_000.0)] = 500.0
    inertia_kg_m2: EngineInertia = 0.0  # engine and generator rotor together
    fuel_lhv_j_per_g: Annotated[float, Field(gt=10_000.0, le=60_000.0)] = 42_600.0
    fuel_density_g_per_l: Annotated[float, Field(gt=500.0, le=1000.0)] = 749.0

    @model_validator(mode="after")
    def _governed_above_cranking(self) -> GensetEngine:
        if self.max_speed_rad_s <= self.crank_speed_rad_s:
            raise ValueError("max_speed_rad_s (the governed speed) must exceed crank_speed_rad_s")
        return self


class Generator(Strict):
    """A generator at one efficiency over its whole map (ADVISOR GC_ETA95), with a power limit."""

    efficiency: Annotated[float, Field(gt=0.5, le=1.0)]
    max_power_w: Annotated[float, Field(gt=100.0, le=2_000_000.0)]


class MapReduction(Strict):
    """A single reduction, final drive included, with a constant efficiency or an efficiency map
    against its output (wheel-side) speed and torque (ADVISOR's TX_1SPD)."""

    ratio: Annotated[float, Field(gt=0.5, le=30.0)]
    efficiency: Annotated[float, Field(gt=0.5, le=1.0)] | None = None
    efficiency_map_file: str | None = None

    @model_validator(mode="after")
    def _one_description(self) -> MapReduction:
        if (self.efficiency is None) == (self.efficiency_map_file is None):
            raise ValueError("give exactly one of efficiency and efficiency_map_file")
        return self


class SpeedBlending(Strict):
    """Share of a braking request the machine may take, linear in vehicle speed between points
    (ADVISOR's wh_fa_dl_brake_frac against wh_fa_dl_brake_mph), the friction brakes the rest."""

    regen_speed_mps: Annotated[list[Annotated[float, Field(ge=0.0, le=500.0)]], Field(min_length=2)]
    regen_share: Annotated[list[Fraction], Field(min_length=2)]

    @model_validator(mode="after")
    def _curve(self) -> SpeedBlending:
        if len(self.regen_share) != len(self.regen_speed_mps):
            raise ValueError("regen_share needs one value per speed of regen_speed_mps")
        if any(b <= a for a, b in pairwise(self.regen_speed_mps)):
            raise ValueError("regen_speed_mps must increase")
        return self


class GensetWindow(Strict):
    soc_low: Fraction
    soc_high: Fraction
    # Once switched, the engine stays on (off) at least this long, unless the SOC is at soc_low.
    engine_min_on_s: Annotated[float, Field(ge=0.0, le=3600.0)]
    engine_min_off_s: Annotated[float, Field(ge=0.0, le=3600.0)]

    @model_validator(mode="after")
    def _ordered(self) -> GensetWindow:
        if self.soc_high <= self.soc_low:
            raise ValueError("soc_high must exceed soc_low")
        return self


class Thermostat(GensetWindow):
    """ADVISOR PTC_SER as shipped: the engine on at soc_low, off at soc_high, at one power."""

    strategy: Literal["thermostat"]
    genset_power_w: Annotated[float, Field(gt=0.0, le=2_000_000.0)]


class PowerFollower(GensetWindow):
    """The engine's power follows the bus's demand plus charge_power_w × (mid-window SOC − SOC),
    between genset_min_power_w and genset_max_power_w (PTC_SER's cs_min_pwr, cs_max_pwr,
    cs_charge_pwr)."""

    strategy: Literal["power_follower"]
    genset_min_power_w: Annotated[float, Field(gt=0.0, le=2_000_000.0)]
    genset_max_power_w: Annotated[float, Field(gt=0.0, le=2_000_000.0)]
    charge_power_w: Annotated[float, Field(ge=0.0, le=1e8)]

    @model_validator(mode="after")
    def _powers(self) -> PowerFollower:
        if self.genset_max_power_w < self.genset_min_power_w:
            raise ValueError("genset_max_power_w must be at least genset_min_power_w")
        return self


SeriesControl = Annotated[Thermostat | PowerFollower, Field(discriminator="strategy")]


class SeriesSpec(VehicleBase):
    """A series hybrid (``powertrain.kind`` = ``series``): engine → generator → bus ← battery →
    traction machine → single reduction → wheels."""

    engine: Annotated[GensetEngine | EfficiencyCurveEngine, Field(discriminator="model")]
    generator: Generator
    machine: Machine
    battery: TractionBattery
    reduction: MapReduction
    brakes: SpeedBlending | BrakeBlending
    accessory: ElectricalAccessory
    control: SeriesControl
    charger: Charger | None = None  # a plug-in: charged from the grid through it

    @model_validator(mode="after")
    def _genset_window_inside_battery_window(self) -> SeriesSpec:
        if not self.battery.soc_min < self.control.soc_low < self.control.soc_high <= self.battery.soc_max:
            raise ValueError("control.soc_low and soc_high must lie inside the battery's window: battery.soc_min < "
                             "control.soc_low < control.soc_high <= battery.soc_max")
        return self



# --- power split (Toyota Hybrid System) ----------------------------------------------------------

class SplitEngine(Strict):
    """The engine on the planet carrier: its torque curves and fuel map. Its speed is a choice of
    the strategy, on the best-efficiency line worked out from the map within the torque curve."""

    torque_curves_file: str
    fuel_map_file: str
    idle_speed_rad_s: Annotated[float, Field(gt=10.0, le=300.0)]
    max_speed_rad_s: Annotated[float, Field(gt=100.0, le=1500.0)]
    inertia_kg_m2: EngineInertia = 0.0
    fuel_lhv_j_per_g: Annotated[float, Field(gt=10_000.0, le=60_000.0)] = 42_600.0
    fuel_density_g_per_l: Annotated[float, Field(gt=500.0, le=1000.0)] = 749.0
    rev_rate_rad_s2: Annotated[float, Field(ge=10.0, le=10_000.0)] = 500.0  # sets the angle a start turns

    @model_validator(mode="after")
    def _governed_above_idle(self) -> SplitEngine:
        if self.max_speed_rad_s <= self.idle_speed_rad_s:
            raise ValueError("max_speed_rad_s (the governed speed) must exceed idle_speed_rad_s")
        return self


class SplitGenerator(Strict):
    """MG1, on the sun gear."""

    torque_limits_file: str
    efficiency_map_file: str
    max_speed_rad_s: Annotated[float, Field(gt=10.0, le=3000.0)]
    rotor_inertia_kg_m2: RotorInertia = 0.0


class SplitMotor(Strict):
    """MG2, on the ring gear with the final drive."""

    torque_limits_file: str
    efficiency_map_file: str
    max_speed_rad_s: Annotated[float, Field(gt=10.0, le=3000.0)]
    rotor_inertia_kg_m2: RotorInertia = 0.0


# The fewest teeth a gear of the planetary may have: the sun's least, and a planet's.
MIN_GEAR_TEETH = 5


class Planetary(Strict):
    sun_teeth: Annotated[int, Field(ge=MIN_GEAR_TEETH, le=500)]
    ring_teeth: Annotated[int, Field(ge=10, le=1000)]
    final_drive_ratio: Annotated[float, Field(gt=0.5, le=30.0)]
    final_drive_efficiency: Annotated[float, Field(gt=0.5, le=1.0)] = 1.0

    @model_validator(mode="after")
    def _room_for_planets(self) -> Planetary:
        """The planets mesh between sun and ring, each of (ring − sun)/2 teeth (prius_jpn's 24): a
        ring of 31 around a sun of 30 had run on planets of half a tooth."""
        if self.ring_teeth <= self.sun_teeth:
            raise ValueError("ring_teeth must exceed sun_teeth")
        least = self.sun_teeth + 2 * MIN_GEAR_TEETH
        if self.ring_teeth < least:
            raise ValueError(f"planetary.ring_teeth: at least sun_teeth + {2 * MIN_GEAR_TEETH}, {least} (a planet "
                             f"between them has (ring − sun)/2 teeth, at least {MIN_GEAR_TEETH}), got {self.ring_teeth}")
        return self


class SplitBattery(InternalResistanceBattery):
    soc_min: Fraction
    soc_max: Fraction

    @model_validator(mode="after")
    def _soc_window(self) -> SplitBattery:
        if self.soc_max <= self.soc_min:
            raise ValueError("soc_max must exceed soc_min")
        if not self.soc_min <= self.soc_initial <= self.soc_max:
            raise ValueError("soc_initial must lie between soc_min and soc_max")
        return self


class RegenShareCurve(Strict):
    """Share of a braking request regenerated through MG2 against speed, linear between points
    (ADVISOR's driveline braking fraction); the friction brakes take the rest."""

    regen_share_speeds_mps: Annotated[list[CurveSpeedMps], Field(min_length=2, max_length=50)]
    regen_shares: Annotated[list[Fraction], Field(min_length=2, max_length=50)]

    @model_validator(mode="after")
    def _curve(self) -> RegenShareCurve:
        if len(self.regen_shares) != len(self.regen_share_speeds_mps):
            raise ValueError("regen_shares needs one share per speed of regen_share_speeds_mps")
        if any(b <= a for a, b in pairwise(self.regen_share_speeds_mps)):
            raise ValueError("regen_share_speeds_mps must increase")
        return self


class ToyotaRules(Strict):
    """A Toyota-like rule set with ADVISOR PTC_PRIUS_JPN's parameters (powertrains/power_split.py)."""

    strategy: Literal["toyota_rules"]
    soc_low: Fraction
    soc_high: Fraction
    soc_target: Fraction
    electric_launch_speed_mps: SpeedMps
    engine_off_below_power_w: PowerW
    engine_must_run_below_soc: Fraction
    charge_power_per_soc_w: Annotated[float, Field(ge=0.0, le=1e7)]
    engine_min_on_s: Annotated[float, Field(ge=0.0, le=600.0)]
    engine_min_off_s: Annotated[float, Field(ge=0.0, le=600.0)]
    # how fast the strategy moves the running engine's speed along its line (MG1 sets it)
    engine_speed_rate_rad_s2: Annotated[float, Field(ge=10.0, le=10_000.0)]

    @model_validator(mode="after")
    def _ordered(self) -> ToyotaRules:
        if not self.soc_low < self.soc_target < self.soc_high:
            raise ValueError("soc_low < soc_target < soc_high is required")
        return self


class PowerSplitSpec(VehicleBase):
    """The power-split hybrid (``powertrain.kind`` = ``power_split``)."""

    engine: SplitEngine
    generator: SplitGenerator
    motor: SplitMotor
    planetary: Planetary
    battery: SplitBattery
    brakes: RegenShareCurve
    accessory: ElectricalAccessory
    control: ToyotaRules


SPECS: dict[str, type[VehicleBase]] = {"ima_parallel": VehicleSpec, "conventional": ConventionalSpec,
                                       "bev": BevSpec, "series": SeriesSpec, "power_split": PowerSplitSpec}
