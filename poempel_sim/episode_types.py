"""Data types shared by the episode runner and everything downstream of it (experiments, sweeps).

An episode is a function of a configuration, a controller and a seed; it returns an
:class:`EpisodeResult`. Policies see an :class:`Observation` each control step and answer with the
commanded end-effector pose. All quantities are SI and expressed in the robot base frame.
"""
from __future__ import annotations

import csv
import io
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

import numpy as np

from poempel_cad.export import write_bytes_atomic


@dataclass(frozen=True)
class ClickEvent:
    """The plug's ridge snapped into a groove.

    Attributes
    ----------
    time_s : float
        Simulation time of the click, s.
    groove : int
        Groove index, 0-based (click number ``groove + 1``).
    """

    time_s: float
    groove: int


@dataclass
class Observation:
    """What a policy sees at one control step (arrays may be reused between steps: copy to keep).

    Attributes
    ----------
    t_s : float
        Time since the episode start, s.
    step : int
        Control step index (1 kHz).
    ee_pos_m : ndarray, shape (3,), m
        Actual position of the controlled point (plug tool frame) in the base frame.
    ee_quat : ndarray, shape (4,)
        Actual orientation, unit quaternion (w, x, y, z).
    ee_vel_m_s : ndarray, shape (3,), m/s
        Actual linear velocity.

        ``ee_quat`` and ``ee_vel_m_s`` are NaN for a policy whose attribute
        ``reads_orientation_and_velocity`` is False (the episode skips computing them).
    wrench_n : ndarray, shape (6,), N and N·m
        Measured external wrench in the base frame (sensor model applied), real robot's convention.
    commanded_pos_m : ndarray, shape (3,), m
        Last commanded position.
    commanded_quat : ndarray, shape (4,)
        Last commanded orientation.
    """

    t_s: float
    step: int
    ee_pos_m: np.ndarray
    ee_quat: np.ndarray
    ee_vel_m_s: np.ndarray
    wrench_n: np.ndarray
    commanded_pos_m: np.ndarray
    commanded_quat: np.ndarray


Policy = Callable[[Observation], "tuple[np.ndarray, np.ndarray] | tuple[np.ndarray, np.ndarray, bool]"]
"""A policy maps an observation to ``(pos_m (3,), quat (4,))``, optionally with a third item ``done``
that ends the episode early."""


AUTHORS_CSV_COLUMNS = (
    "ee_pos_x", "ee_pos_y", "ee_pos_z", "ee_quat_a", "ee_quat_b", "ee_quat_c", "ee_quat_d",
    "ee_wrench_desired_x", "ee_wrench_desired_y", "ee_wrench_desired_z",
    "ee_wrench_desired_torque_x", "ee_wrench_desired_torque_y", "ee_wrench_desired_torque_z",
)


@dataclass
class EpisodeResult:
    """Time series and outcome of one episode.

    Attributes
    ----------
    config : str
        Configuration string.
    seed : int
        Seed of the episode's random generator.
    t_s : ndarray, shape (n,), s
    commanded_pos_m : ndarray, shape (n, 3), m
    commanded_quat : ndarray, shape (n, 4)
    actual_pos_m : ndarray, shape (n, 3), m
    actual_quat : ndarray, shape (n, 4)
    wrench_n : ndarray, shape (n, 6), N and N·m
        Measured external wrench (sensor model applied) in the base frame.
    clicks : list of ClickEvent
    seated_groove : int or None
        Groove (0-based) the plug is seated in at the end, from the simulator state; None if none.
    target_groove : int
        The configuration's target groove (0-based).
    position_error_m : float
        Distance of the final plug pose from the target seated pose, m.
    peak_force_n : float
        Peak norm of the measured force, N.
    diverged : bool
        True when the simulation diverged (NaN, MuJoCo warning, penetration); results are then void.
    divergence_reason : str
    info : dict
        Extra per-method data (e.g. replanning events).
    """

    config: str
    seed: int
    t_s: np.ndarray
    commanded_pos_m: np.ndarray
    commanded_quat: np.ndarray
    actual_pos_m: np.ndarray
    actual_quat: np.ndarray
    wrench_n: np.ndarray
    clicks: list = field(default_factory=list)
    seated_groove: Optional[int] = None
    target_groove: int = 0
    position_error_m: float = float("nan")
    peak_force_n: float = float("nan")
    diverged: bool = False
    divergence_reason: str = ""
    info: dict = field(default_factory=dict)

    @property
    def success(self) -> bool:
        """Seated in the target groove, read from the simulator state, without divergence."""
        return (not self.diverged) and self.seated_groove == self.target_groove

    @property
    def time_to_insertion_s(self) -> Optional[float]:
        """Time of the first click of the target groove, s; None if it never clicked."""
        for c in self.clicks:
            if c.groove == self.target_groove:
                return c.time_s
        return None

    def to_authors_csv(self, path: str | os.PathLike) -> Path:
        """Write the episode in the authors' CSV format (time normalised to [0, 1] first, then
        commanded pose and measured wrench), atomically."""
        t = self.t_s
        span = t[-1] - t[0] if len(t) > 1 else 1.0
        rows = np.column_stack([(t - t[0]) / span, self.commanded_pos_m, self.commanded_quat, self.wrench_n])
        buf = io.StringIO(newline="")
        w = csv.writer(buf)
        w.writerow(["", *AUTHORS_CSV_COLUMNS])
        w.writerows([repr(float(v)) for v in r] for r in rows)
        return write_bytes_atomic(path, buf.getvalue().encode())


class SimulationDiverged(RuntimeError):
    """Raised when an episode diverges (NaN state, MuJoCo warning or penetration beyond the limit)."""
