"""Dynamic Movement Primitive for imitation of one demonstration.

Same transformation system as :class:`~faprodmp.ProDMP` (Ijspeert et al., "Dynamical movement
primitives: learning attractor models for motor behaviors", Neural Computation 25(2), 2013,
doi:10.1162/NECO_a_00393, without the (g - y0) factor on the forcing), integrated exactly between
control steps with the ProDMP closed form, so a step from the measured state needs no Euler error.
"""
from __future__ import annotations

import numpy as np

from .basis import ProDMPBasis, boundary_terms
from .gaussian import ridge_solve
from .prodmp import VELOCITY_WINDOW_S, bc_basis, initial_velocity


class DMP:
    """Deterministic DMP per dimension: :math:`y'' = \\alpha(\\beta(g - y) - y') + x\\sum_i\\phi_i w_i`.

    Parameters
    ----------
    n_dims : int
    n_basis : int, default 20
    tau : float, default 1.0, s
        Duration; time runs on beyond ``tau`` while the phase decays.
    alpha, alpha_phase, bandwidth : float, defaults 25.0, 2.0, 2.0
        As for :class:`~faprodmp.ProDMP`; :math:`\\beta = \\alpha/4`.
    dt : float, default 1e-3, s
        Control step of :meth:`step` and :meth:`open_loop`, and basis grid step.
    ridge : float, default 1e-9
    velocity_window_s : float, default 0.05, s
        The start velocity is the demonstration's least-squares slope over this span
        (:func:`~faprodmp.prodmp.initial_velocity`, as :class:`~faprodmp.ProDMP` takes it); 0 takes
        the first finite difference.

    Attributes
    ----------
    weights_ : ndarray, shape (n_dims, n_basis)
    start_y, start_yd : ndarray, shape (n_dims,)
        Start position and velocity (from the demonstration; change with :meth:`configure`).
    goal_y : ndarray, shape (n_dims,)
        Goal, the last demonstrated position unless changed with :meth:`configure`.
    t : float, s
        Time of the step-by-step execution.
    """

    def __init__(self, n_dims: int, n_basis: int = 20, tau: float = 1.0, alpha: float = 25.0,
                 alpha_phase: float = 2.0, bandwidth: float = 2.0, dt: float = 1e-3, ridge: float = 1e-9,
                 velocity_window_s: float = VELOCITY_WINDOW_S):
        if int(n_dims) < 1:
            raise ValueError(f"n_dims must be >= 1, got {n_dims}")
        self.n_dims, self.n_basis, self.tau, self.alpha = int(n_dims), int(n_basis), float(tau), float(alpha)
        self.alpha_phase, self.bandwidth, self.dt, self.ridge = float(alpha_phase), float(bandwidth), \
            float(dt), float(ridge)
        self.velocity_window_s = float(velocity_window_s)
        self._basis = ProDMPBasis(self.n_basis, self.tau, 0.0, self.alpha, self.alpha_phase,
                                  self.bandwidth, self.dt)
        self.t = 0.0

    def imitate(self, T, Y, goal_y=None) -> "DMP":
        """Learn the forcing weights from one demonstration, with the goal held fixed.

        Parameters
        ----------
        T : ndarray, shape (n_steps,), s
        Y : ndarray, shape (n_steps, n_dims)
        goal_y : ndarray, shape (n_dims,), optional
            Goal of the attractor, default ``Y[-1]``.
        """
        T = np.asarray(T, dtype=float) - float(np.asarray(T, dtype=float)[0])
        Y = np.asarray(Y, dtype=float).reshape(len(T), -1)
        if Y.shape[1] != self.n_dims or len(T) < 3:
            raise ValueError(f"expected Y of shape (n_steps >= 3, {self.n_dims}), got {Y.shape}")
        self.start_y, self.start_yd = Y[0].copy(), initial_velocity(T, Y, self.velocity_window_s)
        self.goal_y = Y[-1].copy() if goal_y is None else np.asarray(goal_y, float).reshape(self.n_dims)
        Hp, _, xi1, xi2, _, _ = bc_basis(self._basis, self._basis.scaled_time(T), 0.0)
        target = (Y - xi1[:, None] * self.start_y - xi2[:, None] * (self.tau * self.start_yd)
                  - Hp[:, -1:] * self.goal_y)
        self.weights_ = ridge_solve(Hp[:, :-1], target, self.ridge).T
        self.reset()
        return self

    def configure(self, start_y=None, start_yd=None, goal_y=None) -> "DMP":
        """Change start position (units), start velocity (units/s) or goal (units)."""
        if start_y is not None:
            self.start_y = np.asarray(start_y, float).reshape(self.n_dims)
        if start_yd is not None:
            self.start_yd = np.asarray(start_yd, float).reshape(self.n_dims)
        if goal_y is not None:
            self.goal_y = np.asarray(goal_y, float).reshape(self.n_dims)
        return self

    def _theta(self) -> np.ndarray:
        if not hasattr(self, "weights_"):
            raise ValueError("DMP is not fitted yet: call imitate(T, Y) first")
        return np.column_stack([self.weights_, self.goal_y]).T  # (K + 1, n_dims)

    def open_loop(self, T=None, run_t: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Roll out from the start state.

        Parameters
        ----------
        T : ndarray, shape (n_steps,), optional, s
            Times; default ``arange(0, run_t + dt/2, dt)``.
        run_t : float, optional, s
            Duration of the default grid, default ``tau``.

        Returns
        -------
        T : ndarray, shape (n_steps,)
        Y : ndarray, shape (n_steps, n_dims), units
        Yd : ndarray, shape (n_steps, n_dims), units/s
        """
        if T is None:
            T = np.arange(0.0, (self.tau if run_t is None else run_t) + 0.5 * self.dt, self.dt)
        T = np.asarray(T, dtype=float)
        Theta = self._theta()
        Hp, Hv, xi1, xi2, dxi1, dxi2 = bc_basis(self._basis, self._basis.scaled_time(T), 0.0)
        v0 = self.tau * self.start_yd
        Y = xi1[:, None] * self.start_y + xi2[:, None] * v0 + Hp @ Theta
        Yd = (dxi1[:, None] * self.start_y + dxi2[:, None] * v0 + Hv @ Theta) / self.tau
        return T, Y, Yd

    def reset(self) -> None:
        """Restart step-by-step execution at t = 0."""
        self.t = 0.0

    def step(self, last_y, last_yd) -> tuple[np.ndarray, np.ndarray]:
        """Advance ``dt`` from the given (measured or commanded) state, exactly for this ODE.

        Parameters
        ----------
        last_y : ndarray, shape (n_dims,), units
        last_yd : ndarray, shape (n_dims,), units/s

        Returns
        -------
        y, yd : ndarray, shape (n_dims,)
            State at ``t + dt``; ``t`` advances.
        """
        Theta = self._theta()
        s0, s1 = self.t / self.tau, (self.t + self.dt) / self.tau
        Phi, dPhi = self._basis.at(np.array([s0, s1]))
        xi1, xi2, dxi1, dxi2 = boundary_terms(np.array([s1 - s0]), self.alpha)
        y0 = np.asarray(last_y, float) - Phi[0] @ Theta
        v0 = self.tau * np.asarray(last_yd, float) - dPhi[0] @ Theta
        y = xi1 * y0 + xi2 * v0 + Phi[1] @ Theta
        yd = (dxi1 * y0 + dxi2 * v0 + dPhi[1] @ Theta) / self.tau
        self.t += self.dt
        return y, yd
