"""Where the socket is and where the seated plug must end, as the operator and the metrics see it.

:class:`SocketTarget` is everything a policy needs to know about the task: the socket's entry point
(top face centre), its axis (unit vector pointing *into* the socket), the groove depths along that
axis and the target groove, and the orientation to keep. The seated target pose of the controlled
point is ``entry + depth_target * axis``.

Sources, in order of preference:

1. ``poempel_cad.assembly`` (``socket_frame(cfg)`` and ``seated_flange_pose(cfg, depth_m)``) once that
   module exists -- the real scene's geometry;
2. a callable handed over by the episode runner (``target_fn(cfg) -> SocketTarget``);
3. :func:`toy_socket_target`, the documented geometry of the 1-D model (:mod:`.toy1d`).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from poempel_cad.config import Config, decode

#: Grid pitch of the toy geometry, m (the grid plates of poempel_cad.params.GridParams).
TOY_GRID_PITCH_M = 0.024
#: Socket entry of grid position (7, 7) in the toy geometry, base frame, m.
TOY_GRID_CENTRE_M = (0.488, -0.012, 0.090)
#: The toy robot's start position (fixed, independent of the socket), base frame, m.
TOY_HOME_M = (0.46, -0.03, 0.19)
#: The orientation every toy episode keeps (w, x, y, z): tool pointing down.
TOY_QUAT = (0.0, 1.0, 0.0, 0.0)
#: How far in front of its socket's entry, along the axis, a toy episode starts when ``TOY_HOME_M``
#: would lie beyond the socket's face plane (or ``start_from`` names a socket), m: as far as
#: ``TOY_HOME_M`` lies above a vertical socket.
TOY_PRE_INSERTION_M = 0.1


@dataclass(frozen=True)
class SocketTarget:
    """The socket of one configuration, in the base frame.

    Attributes
    ----------
    entry_m : ndarray, shape (3,), m
        Centre of the socket's top face (where the bore starts).
    axis : ndarray, shape (3,)
        Unit insertion direction (into the socket).
    groove_depths_m : tuple of float, m
        Depth of every groove below ``entry_m`` along ``axis``.
    target_groove : int
        Target groove, 0-based.
    quat : ndarray, shape (4,)
        Orientation (w, x, y, z) of the controlled point when aligned with the socket.
    """

    entry_m: np.ndarray
    axis: np.ndarray
    groove_depths_m: tuple
    target_groove: int
    quat: np.ndarray

    @property
    def target_depth_m(self) -> float:
        """Depth of the target groove, m."""
        return float(self.groove_depths_m[self.target_groove])

    def point_at_depth(self, depth_m: float) -> np.ndarray:
        """Position of the controlled point with the ridge at ``depth_m`` along the axis, m."""
        return self.entry_m + float(depth_m) * self.axis

    @property
    def seated_pos_m(self) -> np.ndarray:
        """Target seated position, m."""
        return self.point_at_depth(self.target_depth_m)

    def depth_of(self, pos_m: np.ndarray) -> float:
        """Depth of a position along the axis, m (negative above the entry)."""
        return float(np.dot(np.asarray(pos_m) - self.entry_m, self.axis))

    def lateral_of(self, pos_m: np.ndarray) -> np.ndarray:
        """Offset of a position from the axis, perpendicular to it, shape (3,), m."""
        d = np.asarray(pos_m, dtype=float) - self.entry_m
        return d - np.dot(d, self.axis) * self.axis


def socket_axis(cfg: Config) -> np.ndarray:
    """Unit insertion direction of the toy geometry: down when vertical, tilted by the socket holder
    (tilt from vertical, then yaw about vertical)."""
    tilt = np.deg2rad(cfg.socket_tilt_deg)
    yaw = np.deg2rad(cfg.socket_yaw_deg)
    opening = np.array([np.sin(tilt) * np.cos(yaw), np.sin(tilt) * np.sin(yaw), np.cos(tilt)])
    return -opening


def toy_socket_target(cfg: Config | str) -> SocketTarget:
    """Socket of a configuration in the toy geometry (grid pitch ``TOY_GRID_PITCH_M``)."""
    cfg = decode(cfg) if isinstance(cfg, str) else cfg
    cx, cy, cz = TOY_GRID_CENTRE_M
    entry = np.array([cx + TOY_GRID_PITCH_M * (cfg.grid_x - 7), cy + TOY_GRID_PITCH_M * (cfg.grid_y - 7), cz])
    depths = tuple(d * 1e-3 for d in cfg.groove_depths_mm)
    return SocketTarget(entry, socket_axis(cfg), depths, cfg.target_groove, np.array(TOY_QUAT))


def toy_pre_insertion_m(cfg: Config | str) -> np.ndarray:
    """Start position in front of a configuration's toy socket: ``entry - TOY_PRE_INSERTION_M * axis``, m."""
    t = toy_socket_target(cfg)
    return np.asarray(t.entry_m, float) - TOY_PRE_INSERTION_M * np.asarray(t.axis, float)


def _mat2quat(R: np.ndarray) -> np.ndarray:
    import mujoco
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).ravel())
    return q


def assembly_socket_target(cfg: Config | str, point: str = "plug") -> SocketTarget:
    """Socket of a configuration from ``poempel_cad.assembly`` (the real scene's geometry).

    Parameters
    ----------
    cfg : Config or str
    point : {"plug", "flange"}
        The controlled point: the plug frame (ridge crest, at the socket's top-face centre for depth
        0) or the Franka flange (``seated_flange_pose``).
    """
    from poempel_cad import assembly  # soft dependency: only when used
    cfg = decode(cfg) if isinstance(cfg, str) else cfg
    depths = tuple(d * 1e-3 for d in cfg.groove_depths_mm)
    T_S = assembly.socket_frame(cfg)
    axis = -np.asarray(T_S[:3, 2], float)  # socket z points out of the opening
    T_F = assembly.seated_flange_pose(cfg, 0.0)
    if point == "flange":
        entry, quat = T_F[:3, 3], _mat2quat(T_F[:3, :3])
    elif point == "plug":
        entry = (T_F @ assembly.plug_frame_in_flange(cfg))[:3, 3]
        # The scene may turn the tool about the plug axis to keep the wrist off the table
        # (poempel_sim.scene.tool_turn); the operator must command the orientation the scene uses,
        # or its first move swings the wrist through that turn.
        from poempel_sim.scene import scene_info
        quat = np.asarray(scene_info(cfg).tcp_quat, float)
    else:
        raise ValueError(f"point must be 'plug' or 'flange', got {point!r}")
    return SocketTarget(np.asarray(entry, float), axis / np.linalg.norm(axis), depths, cfg.target_groove,
                        quat)


TargetFn = Callable[[Config | str], SocketTarget]
