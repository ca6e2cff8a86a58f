"""Probabilistic Dynamic Movement Primitives (ProDMP).

Li, Celik, Neumann et al., "ProDMP: A Unified Perspective on Dynamic and Probabilistic Movement
Primitives", IEEE RA-L 8(4), 2023, doi:10.1109/LRA.2023.3248443. The formulation is the one of the
authors' reference implementation; ``docs/faprodmp.md`` gives the equations as implemented here.
"""
from __future__ import annotations

import copy
from typing import Sequence

import numpy as np

from .basis import ProDMPBasis, boundary_terms
from .gaussian import ridge_solve, weight_moments
from .primitive import GaussianPrimitive, as_demo_list


def bc_basis(basis: ProDMPBasis, s: np.ndarray, s0: float) -> tuple[np.ndarray, ...]:
    """Weight basis with the boundary conditions at ``s0`` folded in.

    .. math::
        H(s) = \\Phi(s) - \\xi_1(s)\\Phi(s_0) - \\xi_2(s)\\Phi'(s_0)

    Parameters
    ----------
    basis : ProDMPBasis
    s : ndarray, shape (n,)
        Scaled times.
    s0 : float
        Scaled time of the boundary conditions.

    Returns
    -------
    Hp, Hv : ndarray, shape (n, K + 1)
        Position basis and its derivative in s.
    xi1, xi2, dxi1, dxi2 : ndarray, shape (n,)
    """
    Phi, dPhi = basis.at(s)
    Phi0, dPhi0 = basis.at(np.array([s0]))
    xi1, xi2, dxi1, dxi2 = boundary_terms(s - s0, basis.alpha)
    Hp = Phi - xi1[:, None] * Phi0 - xi2[:, None] * dPhi0
    Hv = dPhi - dxi1[:, None] * Phi0 - dxi2[:, None] * dPhi0
    return Hp, Hv, xi1, xi2, dxi1, dxi2


#: Default span of the initial-velocity fit, s (:func:`initial_velocity`).
VELOCITY_WINDOW_S = 0.05


def initial_velocity(T: np.ndarray, Y: np.ndarray, window_s: float = VELOCITY_WINDOW_S) -> np.ndarray:
    """Least-squares slope of the samples within ``window_s`` of the first, units/s.

    Why not the first finite difference: on a 1 kHz force signal with 0.3 N of noise that
    difference has a std of about 420 N/s, and the boundary term ξ₂τẏ₀ of a ProDMP turns it into a
    transient of several newtons that the K-basis weights cannot cancel. At least the first two
    samples are used, so ``window_s = 0`` gives exactly the first finite difference.

    Parameters
    ----------
    T : ndarray, shape (n_steps,), s
    Y : ndarray, shape (..., n_steps, n_dims)
    window_s : float, s

    Returns
    -------
    ndarray, shape (..., n_dims)
    """
    T = np.asarray(T, dtype=float)
    n = max(2, int(np.searchsorted(T, T[0] + window_s * (1 + 1e-9), side="right")))
    t = T[:n] - T[:n].mean()
    Yw = np.asarray(Y, dtype=float)[..., :n, :]
    return np.einsum("i,...id->...d", t, Yw - Yw.mean(axis=-2, keepdims=True)) / (t @ t)


def fit_prodmp_weights(basis: ProDMPBasis, T: np.ndarray, Y: np.ndarray, ridge: float,
                       yd0: np.ndarray | None = None,
                       velocity_window_s: float = VELOCITY_WINDOW_S) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Ridge fit of one demonstration, boundary conditions from its first sample and first slope.

    Parameters
    ----------
    T : ndarray, shape (n_steps,), s
    Y : ndarray, shape (n_steps, n_dims)
    ridge : float
    yd0 : ndarray, shape (n_dims,), optional
        Known initial velocity, units/s; default :func:`initial_velocity` over
        ``velocity_window_s``.

    Returns
    -------
    theta : ndarray, shape (n_dims * (K + 1),)
        ``[w_1..w_K, g]`` per dimension, dimension-major.
    y0, yd0 : ndarray, shape (n_dims,)
        Initial position (first sample) and velocity, per s.
    """
    y0 = Y[0]
    yd0 = initial_velocity(T, Y, velocity_window_s) if yd0 is None else np.asarray(yd0, dtype=float)
    s = basis.scaled_time(T)
    Hp, _, xi1, xi2, _, _ = bc_basis(basis, s, s[0])
    target = Y - xi1[:, None] * y0 - xi2[:, None] * (basis.tau * yd0)
    return ridge_solve(Hp, target, ridge).T.ravel(), y0, yd0


class ProDMP(GaussianPrimitive):
    """Probabilistic Dynamic Movement Primitive over ``n_dims`` independent-basis dimensions.

    Per dimension the position is

    .. math::
        y(s) = \\xi_1(s) y_0 + \\xi_2(s)\\tau\\dot y_0 + H(s)\\,\\theta, \\quad
        \\theta = [w_1 \\dots w_K, g],

    the exact solution of :math:`y'' = \\alpha(\\beta(g - y) - y') + x\\sum_i \\phi_i w_i` with
    :math:`\\beta = \\alpha/4`, :math:`s = \\max(0, (t - t_d)/\\tau)` and :math:`\\dot y = y'/\\tau`.
    The weights of all dimensions form one Gaussian :math:`N(\\mu_\\theta, \\Sigma_\\theta)`.

    Parameters
    ----------
    n_dims : int
        Number of dimensions.
    n_basis : int, default 20
        Basis functions K per dimension (plus one goal parameter).
    tau : float, default 1.0, s
        Time scale (duration of the movement).
    delay : float, default 0.0, s
        Time :math:`t_d` at which the phase starts.
    alpha : float, default 25.0
        Spring constant of the transformation system, :math:`\\beta = \\alpha/4` (critical damping).
    alpha_phase : float, default 2.0
        Phase decay :math:`\\alpha_x`.
    bandwidth : float, default 2.0
        Bandwidth factor bw of the basis.
    dt : float, default 1e-3, s
        Step of the grid on which the basis integrals are evaluated (cumulative trapezoid).
    ridge : float, default 1e-9
        Ridge of the per-demonstration regression.
    cov_floor : float or array, shape (n_dims,), default 1e-8, units²
        Added to the diagonal of the position covariance, per dimension in that dimension's unit
        squared (1e-8 m² is a 0.1 mm std). Also the default observation noise of :meth:`condition`.
    vel_cov_floor : float or array, shape (n_dims,), optional, units²/s²
        The same for velocities; defaults to ``cov_floor / tau**2``.
    names : sequence of str, optional
        Names of the dimensions (used by I/O, plots and the CLI).
    velocity_window_s : float, default 0.05, s
        Each demonstration's initial velocity is the least-squares slope over this span
        (:func:`initial_velocity`); 0 takes the first finite difference.

    Attributes
    ----------
    weight_mean_ : ndarray, shape (n_dims * (K + 1),)
    weight_cov_ : ndarray, shape (n_dims * (K + 1), n_dims * (K + 1))
    weights_ : ndarray, shape (n_demos, n_dims * (K + 1))
        Weights of each demonstration.
    t0_ : float, s
        Time of the boundary conditions.
    y0_, yd0_ : ndarray, shape (n_dims,)
        Boundary position (units) and velocity (units/s), the demonstration mean after :meth:`fit`.
    y0s_, yd0s_ : ndarray, shape (n_demos, n_dims)
        Boundary conditions of each demonstration.
    """

    kind = "ProDMP"
    _fitted_attrs = ("weight_mean_", "weight_cov_", "weights_", "t0_", "y0_", "yd0_", "y0s_", "yd0s_")

    def __init__(self, n_dims: int, n_basis: int = 20, tau: float = 1.0, delay: float = 0.0,
                 alpha: float = 25.0, alpha_phase: float = 2.0, bandwidth: float = 2.0,
                 dt: float = 1e-3, ridge: float = 1e-9, cov_floor=1e-8, vel_cov_floor=None,
                 names: Sequence[str] | None = None, velocity_window_s: float = VELOCITY_WINDOW_S):
        if not dt > 0:
            raise ValueError(f"dt must be > 0 s, got {dt}")
        if not velocity_window_s >= 0:
            raise ValueError(f"velocity_window_s must be >= 0 s, got {velocity_window_s}")
        self.velocity_window_s = float(velocity_window_s)
        self._init_common(n_dims, n_basis, tau, cov_floor, vel_cov_floor, names, ridge)
        self.delay, self.alpha = float(delay), float(alpha)
        self.alpha_phase, self.bandwidth, self.dt = float(alpha_phase), float(bandwidth), float(dt)
        self._basis = ProDMPBasis(self.n_basis, self.tau, self.delay, self.alpha, self.alpha_phase,
                                  self.bandwidth, self.dt)

    @property
    def n_weights_per_dim(self) -> int:
        """K + 1 (forcing weights and goal)."""
        return self.n_basis + 1

    def hyper_parameters(self) -> dict:
        """Constructor keywords, JSON-serialisable."""
        return dict(n_dims=self.n_dims, n_basis=self.n_basis, tau=self.tau, delay=self.delay,
                    alpha=self.alpha, alpha_phase=self.alpha_phase, bandwidth=self.bandwidth,
                    dt=self.dt, ridge=self.ridge, cov_floor=self.cov_floor.tolist(),
                    vel_cov_floor=self.vel_cov_floor.tolist(), names=self.names,
                    velocity_window_s=self.velocity_window_s)

    # ------------------------------------------------------------------ learning
    def fit(self, T, Y, yd0=None) -> "ProDMP":
        """Fit the weight distribution from demonstrations.

        Each demonstration is fitted by ridge regression with its own boundary conditions (first
        sample and :func:`initial_velocity` over ``velocity_window_s``); the distribution is the sample mean and
        unbiased covariance of the weights.

        Parameters
        ----------
        T : ndarray, shape (n_steps,) or (n_demos, n_steps) or list of arrays, s
        Y : ndarray, shape (n_demos, n_steps, n_dims) or list of (n_steps_i, n_dims) arrays
        yd0 : ndarray, shape (n_demos, n_dims), optional, units/s
            Known initial velocities; default :func:`initial_velocity` of each demonstration.

        Returns
        -------
        self
        """
        Ts, Ys = as_demo_list(T, Y)
        if len(Ys) < 2:
            raise ValueError(f"need at least 2 demonstrations for a distribution, got {len(Ys)}")
        for i, y in enumerate(Ys):
            if y.shape[1] != self.n_dims:
                raise ValueError(f"demonstration {i} has {y.shape[1]} dimensions, expected {self.n_dims}")
        if yd0 is not None:
            yd0 = np.asarray(yd0, dtype=float).reshape(len(Ys), self.n_dims)
        W, Y0, YD0 = self._fit_weights(Ts, Ys, yd0)
        self.weights_, self.y0s_, self.yd0s_ = W, Y0, YD0
        self.weight_mean_, self.weight_cov_ = weight_moments(W)
        self.t0_ = float(np.mean([t[0] for t in Ts]))
        self.y0_, self.yd0_ = Y0.mean(axis=0), YD0.mean(axis=0)
        self._L = None
        return self

    def _fit_weights(self, Ts, Ys, yd0_known=None):
        same_t = all(t.shape == Ts[0].shape and np.array_equal(t, Ts[0]) for t in Ts)
        if same_t:  # one solve with every demonstration and dimension as a right-hand side
            T = Ts[0]
            Y = np.stack(Ys)  # (N, n, D)
            y0 = Y[:, 0]
            yd0 = initial_velocity(T, Y, self.velocity_window_s) if yd0_known is None else yd0_known
            s = self._basis.scaled_time(T)
            Hp, _, xi1, xi2, _, _ = bc_basis(self._basis, s, s[0])
            target = Y - xi1[None, :, None] * y0[:, None] - xi2[None, :, None] * (self.tau * yd0[:, None])
            n, D, N = len(T), self.n_dims, len(Ys)
            theta = ridge_solve(Hp, target.transpose(1, 0, 2).reshape(n, N * D), self.ridge)
            W = theta.reshape(self.n_weights_per_dim, N, D).transpose(1, 2, 0).reshape(N, -1)
            return W, y0, yd0
        out = [fit_prodmp_weights(self._basis, t, y, self.ridge,
                                  None if yd0_known is None else yd0_known[i], self.velocity_window_s)
               for i, (t, y) in enumerate(zip(Ts, Ys))]
        return tuple(np.stack(a) for a in zip(*out))

    # ------------------------------------------------------------------ evaluation
    def _terms(self, T):
        s = self._basis.scaled_time(np.atleast_1d(np.asarray(T, dtype=float)))
        s0 = float(self._basis.scaled_time(self.t0_))
        return bc_basis(self._basis, s, s0)

    def _base(self, xi, dxi, derivative):
        """Boundary-condition part of the trajectory, shape (n, n_dims)."""
        xi1, xi2 = (xi if derivative == 0 else dxi)
        b = xi1[:, None] * self.y0_ + xi2[:, None] * (self.tau * self.yd0_)
        return b if derivative == 0 else b / self.tau

    def _design(self, T, derivative):
        Hp, Hv, xi1, xi2, dxi1, dxi2 = self._terms(T)
        if derivative not in (0, 1):
            raise ValueError(f"derivative must be 0 (position) or 1 (velocity), got {derivative}")
        H = Hp if derivative == 0 else Hv / self.tau
        return H, self._base((xi1, xi2), (dxi1, dxi2), derivative)

    def trajectory(self, T, weights, y0=None, yd0=None, t0=None, derivative: int = 0) -> np.ndarray:
        """Trajectory of given weights and boundary conditions.

        Parameters
        ----------
        T : ndarray, shape (n_steps,), s
        weights : ndarray, shape (n_dims * (K + 1),)
        y0, yd0 : ndarray, shape (n_dims,), optional
            Boundary position and velocity; default the model's.
        t0 : float, optional, s
            Time of the boundary conditions; default the model's (0 before fitting).
        derivative : {0, 1}

        Returns
        -------
        Y : ndarray, shape (n_steps, n_dims)
        """
        m = copy.copy(self)
        m.t0_ = float(getattr(self, "t0_", self.delay) if t0 is None else t0)
        m.y0_ = np.asarray(getattr(self, "y0_", np.zeros(self.n_dims)) if y0 is None else y0, float)
        m.yd0_ = np.asarray(getattr(self, "yd0_", np.zeros(self.n_dims)) if yd0 is None else yd0, float)
        H, b = m._design(T, derivative)
        Theta = np.asarray(weights, dtype=float).reshape(self.n_dims, self.n_weights_per_dim).T
        return b + H @ Theta

    def reconstruct(self, i: int, T, derivative: int = 0) -> np.ndarray:
        """Trajectory of demonstration ``i`` (its weights and boundary conditions), (n_steps, n_dims)."""
        self._check_fitted()
        return self.trajectory(T, self.weights_[i], self.y0s_[i], self.yd0s_[i], derivative=derivative)

    def replan(self, t: float, y=None, yd=None) -> "ProDMP":
        """Re-anchor the boundary conditions at time ``t`` on the current state.

        Position and velocity of the new mean at ``t`` equal ``y`` and ``yd`` exactly.

        Parameters
        ----------
        t : float, s
        y : ndarray, shape (n_dims,), optional, units
            Current position; default the current mean at ``t``.
        yd : ndarray, shape (n_dims,), optional, units/s
            Current velocity; default the current mean velocity at ``t``.
        """
        self._check_fitted()
        y = self.mean([t])[0] if y is None else np.asarray(y, dtype=float).reshape(self.n_dims)
        yd = self.mean([t], 1)[0] if yd is None else np.asarray(yd, dtype=float).reshape(self.n_dims)
        return self._with(t0_=float(t), y0_=y.copy(), yd0_=yd.copy())
