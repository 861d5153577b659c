"""hevsim: forward-facing simulation of hybrid electric vehicles on drive cycles."""

from .batch import factorial, simulate_batch, variant
from .cycles import CycleGapWarning, DriveCycle, FluctuatingCycleWarning, OffSampleStepWarning, list_cycles, load_cycle
from .errors import InputError
from .results import Result, Summary
from .simulate import simulate
from .vehicles import Vehicle, list_vehicles, load_vehicle

__all__ = ["CycleGapWarning", "DriveCycle", "FluctuatingCycleWarning", "InputError", "OffSampleStepWarning", "Result",
           "Summary", "Vehicle", "factorial", "list_cycles", "list_vehicles", "load_cycle", "load_vehicle", "simulate",
           "simulate_batch", "variant"]
__version__ = "0.1.0"
