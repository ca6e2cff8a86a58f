"""Force-Aware ProDMP: one ProDMP over D positions and F forces (forces unscaled, in N).

Conditioning on measured forces moves the positions through the weight correlation learned from the
demonstrations (Kalman update in weight space). See ``docs/faprodmp.md``.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from .primitive import per_dim
from .prodmp import ProDMP

#: default observation noise of force conditioning, N² ((2 N)², stable in closed loop, REFERENCE §10)
DEFAULT_FORCE_NOISE_N2 = 4.0
#: default observation noise of position conditioning, m² ((1 mm)²)
DEFAULT_POSITION_NOISE_M2 = 1e-6


def _noise(value, default: np.ndarray, idx: list[int], name: str) -> np.ndarray:
    """Observation noise of the selected dims: default, scalar, per kind, or per selected dim."""
    if value is None:
        return default[idx]
    v = np.asarray(value, dtype=float)
    if v.ndim == 0:
        return per_dim(v, len(idx), name)
    if v.size == len(default):
        return per_dim(v, len(default), name)[idx]
    return per_dim(v, len(idx), name)


class FAProDMP(ProDMP):
    """ProDMP over ``[positions (m); forces (N)]``; ``n_pos`` and ``n_force`` may differ.

    Parameters
    ----------
    n_pos : int, default 3
        Position dimensions D, m.
    n_force : int, default 3
        Force dimensions F, N.
    position_names, force_names : sequence of str, optional
        Default ``x, y, z`` (or ``p0..``/``f0..`` if not 3). The model's ``names`` are
        ``pos_<name>`` and ``force_<name>``.
    position_floor : float or array, shape (n_pos,), default 1e-8, m²
        Covariance floor of positions ((0.1 mm)²).
    force_floor : float or array, shape (n_force,), default 1e-2, N²
        Covariance floor of forces ((0.1 N)²).
    position_noise : float or array, shape (n_pos,), default 1e-6, m²
        Observation noise of position conditioning ((1 mm)²).
    force_noise : float or array, shape (n_force,), default 4.0, N²
        Observation noise of force conditioning, (2 N)². Near-exact force conditioning, (0.1 N)²,
        ran away in closed loop in our feasibility study; (2 N)² was stable. Use a small value only
        to reproduce a force exactly (e.g. in tests).
    n_basis, tau, delay, alpha, alpha_phase, bandwidth, dt, ridge, velocity_window_s
        As for :class:`~faprodmp.ProDMP` (defaults 20, 1 s, 0 s, 25, 2, 2, 1e-3 s, 1e-9, 0.05 s).
    """

    kind = "FAProDMP"

    def __init__(self, n_pos: int = 3, n_force: int = 3, position_names: Sequence[str] | None = None,
                 force_names: Sequence[str] | None = None, position_floor=1e-8, force_floor=1e-2,
                 position_noise=DEFAULT_POSITION_NOISE_M2, force_noise=DEFAULT_FORCE_NOISE_N2,
                 n_basis: int = 20, tau: float = 1.0, delay: float = 0.0, alpha: float = 25.0,
                 alpha_phase: float = 2.0, bandwidth: float = 2.0, dt: float = 1e-3, ridge: float = 1e-9,
                 velocity_window_s: float = 0.05):
        if int(n_pos) < 0 or int(n_force) < 1:
            raise ValueError(f"need n_pos >= 0 and n_force >= 1, got {n_pos} and {n_force}")
        self.n_pos, self.n_force = int(n_pos), int(n_force)
        xyz = ["x", "y", "z"]
        self.position_names = list(position_names) if position_names is not None else (
            xyz if self.n_pos == 3 else [f"p{i}" for i in range(self.n_pos)])
        self.force_names = list(force_names) if force_names is not None else (
            xyz if self.n_force == 3 else [f"f{i}" for i in range(self.n_force)])
        if len(self.position_names) != self.n_pos or len(self.force_names) != self.n_force:
            raise ValueError(f"got {len(self.position_names)} position and {len(self.force_names)} force "
                             f"names for {self.n_pos} positions and {self.n_force} forces")
        floor = np.concatenate([per_dim(position_floor, self.n_pos, "position_floor"),
                                per_dim(force_floor, self.n_force, "force_floor")])
        names = [f"pos_{n}" for n in self.position_names] + [f"force_{n}" for n in self.force_names]
        super().__init__(self.n_pos + self.n_force, n_basis=n_basis, tau=tau, delay=delay, alpha=alpha,
                         alpha_phase=alpha_phase, bandwidth=bandwidth, dt=dt, ridge=ridge,
                         cov_floor=floor, names=names, velocity_window_s=velocity_window_s)
        self.position_noise = per_dim(position_noise, self.n_pos, "position_noise")
        self.force_noise = per_dim(force_noise, self.n_force, "force_noise")

    def hyper_parameters(self) -> dict:
        hp = super().hyper_parameters()
        for k in ("n_dims", "cov_floor", "vel_cov_floor", "names"):
            hp.pop(k)
        hp.update(n_pos=self.n_pos, n_force=self.n_force, position_names=self.position_names,
                  force_names=self.force_names, position_floor=self.cov_floor[:self.n_pos].tolist(),
                  force_floor=self.cov_floor[self.n_pos:].tolist())
        return hp

    @property
    def position_slice(self) -> slice:
        """Columns of positions in trajectories."""
        return slice(0, self.n_pos)

    @property
    def force_slice(self) -> slice:
        """Columns of forces in trajectories."""
        return slice(self.n_pos, self.n_dims)

    def fit(self, T, Y=None, *, positions=None, forces=None) -> "FAProDMP":
        """Fit from demonstrations of positions and forces.

        Parameters
        ----------
        T : ndarray, shape (n_steps,) or list, s
        Y : ndarray, shape (n_demos, n_steps, n_pos + n_force), optional
            Positions (m) then forces (N). Or give them apart:
        positions : ndarray, shape (n_demos, n_steps, n_pos), m
        forces : ndarray, shape (n_demos, n_steps, n_force), N
        """
        if Y is None:
            if positions is None or forces is None:
                raise ValueError("give Y, or both positions and forces")
            Y = [np.column_stack([p, f]) for p, f in zip(positions, forces)]
        return super().fit(T, Y)

    def _kind_dims(self, dims, names: list[str], n: int, kind: str) -> list[int]:
        if dims is None:
            return list(range(n))
        out = []
        for d in np.atleast_1d(np.asarray(dims, dtype=object)).tolist():
            if isinstance(d, str):
                if d not in names:
                    raise ValueError(f"unknown {kind} dimension {d!r}; known: {', '.join(names)}")
                d = names.index(d)
            if not 0 <= int(d) < n:
                raise ValueError(f"{kind} dimension index {d} out of range 0..{n - 1}")
            out.append(int(d))
        return out

    def condition(self, t, positions=None, forces=None, position_dims=None, force_dims=None,
                  noise=None, position_noise=None, force_noise=None) -> "FAProDMP":
        """Condition on positions, forces, or both, of chosen dimensions at times ``t``.

        Parameters
        ----------
        t : float or array_like, shape (m,), s
        positions : array_like, shape (m, n_sel_pos) or (n_sel_pos,), optional, m
        forces : array_like, shape (m, n_sel_force) or (n_sel_force,), optional, N
        position_dims, force_dims : sequence of int or name, optional
            Observed dimensions within positions / forces (default all of the given kind).
        noise : float or tuple (position_noise, force_noise), optional
            Shorthand for the two keywords below (a float sets both, in each kind's unit²).
        position_noise : float or array, optional, m²
            Default ``self.position_noise``.
        force_noise : float or array, optional, N²
            Default ``self.force_noise`` ((2 N)² unless set).

        Returns
        -------
        FAProDMP
            A new, conditioned model.
        """
        if positions is None and forces is None:
            raise ValueError("condition needs positions, forces, or both")
        if noise is not None:
            position_noise, force_noise = (noise, noise) if np.ndim(noise) == 0 else noise
        t = np.atleast_1d(np.asarray(t, dtype=float))
        dims, values, r = [], [], []
        if positions is not None:
            pd = self._kind_dims(position_dims, self.position_names, self.n_pos, "position")
            pv = np.asarray(positions, float)
            if pv.size != len(t) * len(pd):
                raise ValueError(f"positions has {pv.size} values; expected {len(t)} time(s) x {len(pd)} dims")
            dims += pd
            values.append(pv.reshape(len(t), len(pd)))
            r.append(_noise(position_noise, self.position_noise, pd, "position_noise"))
        if forces is not None:
            fd = self._kind_dims(force_dims, self.force_names, self.n_force, "force")
            fv = np.asarray(forces, float)
            if fv.size != len(t) * len(fd):
                raise ValueError(f"forces has {fv.size} values; expected {len(t)} time(s) x {len(fd)} dims")
            dims += [self.n_pos + d for d in fd]
            values.append(fv.reshape(len(t), len(fd)))
            r.append(_noise(force_noise, self.force_noise, fd, "force_noise"))
        return ProDMP.condition(self, t, np.concatenate(values, axis=1), dims=dims, derivative=0,
                                noise=np.concatenate(r))
