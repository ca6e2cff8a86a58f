"""faprodmp: DMP, ProMP, ProDMP and Force-Aware ProDMP in NumPy, with event-based force replanning.

Units are SI throughout: positions in m, forces in N, times in s.
"""
from .dmp import DMP
from .faprodmp import DEFAULT_FORCE_NOISE_N2, DEFAULT_POSITION_NOISE_M2, FAProDMP
from .modes import ModeSwitch, ModeSwitchingReplanner, split_modes
from .io import load_demo_csv, load_demos, load_model, resample, save_model
from .prodmp import ProDMP
from .promp import ProMP
from .replan import ForceEventReplanner, ReplanEvent, basis_bandwidth_hz, phase_stop_rate, push_shortfall

__all__ = ["DMP", "ProMP", "ProDMP", "FAProDMP", "ForceEventReplanner", "ReplanEvent", "basis_bandwidth_hz",
           "phase_stop_rate", "push_shortfall", "ModeSwitchingReplanner", "ModeSwitch", "split_modes", "load_demos", "load_demo_csv", "resample", "save_model", "load_model",
           "DEFAULT_FORCE_NOISE_N2", "DEFAULT_POSITION_NOISE_M2"]
