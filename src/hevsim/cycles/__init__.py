"""Drive cycles: speed and grade against time, the shipped standard cycles and a CSV reader."""

from hevsim.cycles.csv_reader import cycle_path, list_cycles, load_cycle
from hevsim.cycles.drive_cycle import (CycleGapWarning, DriveCycle, FluctuatingCycleWarning, OffSampleStepWarning,
                                      concatenate)

__all__ = ["CycleGapWarning", "DriveCycle", "FluctuatingCycleWarning", "OffSampleStepWarning", "concatenate",
           "cycle_path", "list_cycles", "load_cycle"]
