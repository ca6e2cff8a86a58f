"""Torque controllers for our Panda: Cartesian and joint impedance.

:class:`CartesianImpedance` is the control law of the real robot's Cartesian impedance example
controller, with MuJoCo's ``qfrc_bias`` in place of the robot's internal gravity and Coriolis
compensation:

.. math::

    \\tau = J^T(-K e - D J \\dot q)
          + (I - J^T J^{T+})\\,(k_{ns}(q_{ns} - q) - 2\\sqrt{k_{ns}}\\,\\dot q)
          + \\tau_{bias}

with :math:`e = [x - x_d;\\ \\mathrm{rotvec}(q\\,q_d^{-1})]` in the world frame (q is flipped when
:math:`q\\cdot q_d < 0`), :math:`D = 2\\zeta\\sqrt{K}` (unit-mass convention of the example) and the
damped pseudo-inverse :math:`J^{T+} = (J J^T + \\lambda^2 I)^{-1} J`, which needs one 6×6 Cholesky
solve per step instead of an SVD.

Run a controller between :func:`mujoco.mj_step1` and :func:`mujoco.mj_step2` so that kinematics,
Jacobian and bias forces belong to the current state (:func:`step_with`).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from poempel_sim import panda as P


# ----------------------------------------------------------------------------------------------
# Small numerics shared by the controllers
# ----------------------------------------------------------------------------------------------

def quat_error_rotvec(quat, quat_d, out=None) -> np.ndarray:
    """Rotation vector of :math:`q\\,q_d^{-1}` (world frame), after the sign flip of q.

    Parameters
    ----------
    quat, quat_d : ndarray, shape (4,)
        Current and desired unit quaternions (w, x, y, z).
    out : ndarray, shape (3,), optional

    Returns
    -------
    rotvec : ndarray, shape (3,), rad
        Axis times angle of the rotation that takes the desired orientation to the current one.
    """
    out = np.zeros(3) if out is None else out
    q = np.asarray(quat, dtype=float)
    if np.dot(q, quat_d) < 0.0:
        q = -q
    inv = np.empty(4)
    err = np.empty(4)
    mujoco.mju_negQuat(inv, np.asarray(quat_d, dtype=float))
    mujoco.mju_mulQuat(err, q, inv)
    mujoco.mju_quat2Vel(out, err, 1.0)
    return out


def damping_from_stiffness(k, damping_ratio: float = 1.0):
    """Damping :math:`D = 2\\zeta\\sqrt{K}` (unit-mass convention of the real example).

    Parameters
    ----------
    k : float or ndarray
        Stiffness, N/m or N·m/rad.
    damping_ratio : float
        ζ, dimensionless.

    Returns
    -------
    d : float or ndarray, N·s/m or N·m·s/rad
    """
    k = np.asarray(k, dtype=float)
    if np.any(k < 0):
        raise ValueError(f"stiffness must be >= 0, got {k}")
    if damping_ratio < 0:
        raise ValueError(f"damping_ratio must be >= 0, got {damping_ratio}")
    return 2.0 * damping_ratio * np.sqrt(k)


class _TorqueLimiter:
    """Torque-rate then torque saturation, with preallocated state."""

    def __init__(self, tau_max_nm, rate_max_nm_s, dt_s):
        self.tau_max = np.asarray(tau_max_nm, dtype=float).copy()
        self.step_max = np.asarray(rate_max_nm_s, dtype=float) * dt_s if rate_max_nm_s is not None \
            else None
        self.tau_min = -self.tau_max
        self.step_min = None if self.step_max is None else -self.step_max
        self.prev = np.zeros_like(self.tau_max)
        self._d = np.zeros_like(self.tau_max)

    def reset(self, tau_prev=None):
        self.prev[:] = 0.0 if tau_prev is None else tau_prev

    def rate_limit(self, tau):
        """Limit the change of ``tau`` since the last call (in place); remember it."""
        if self.step_max is not None:
            # np.minimum/np.maximum: several times cheaper than np.clip on 7-vectors
            np.subtract(tau, self.prev, out=self._d)
            np.minimum(self._d, self.step_max, out=self._d)
            np.maximum(self._d, self.step_min, out=self._d)
            np.add(self.prev, self._d, out=tau)
        self.prev[:] = tau
        return tau

    def clip(self, tau):
        np.minimum(tau, self.tau_max, out=tau)
        np.maximum(tau, self.tau_min, out=tau)
        return tau


def _arm_slices(model, prefix):
    dofs = P.arm_dof_indices(model, prefix)
    acts = P.arm_actuator_ids(model, prefix)
    dof_sl = slice(dofs[0], dofs[0] + 7) if np.all(np.diff(dofs) == 1) else dofs
    act_sl = slice(acts[0], acts[0] + 7) if np.all(np.diff(acts) == 1) else acts
    qpos = P.arm_qpos_indices(model, prefix)
    qpos_sl = slice(qpos[0], qpos[0] + 7) if np.all(np.diff(qpos) == 1) else qpos
    return dof_sl, qpos_sl, act_sl


# ----------------------------------------------------------------------------------------------
# Cartesian impedance
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class CartesianImpedanceConfig:
    """Gains and limits of :class:`CartesianImpedance`.

    The defaults are our insertion gains, stable at 1 ms. The real robot's example controller
    defaults to ``k_trans_n_per_m=200``, ``k_rot_nm_per_rad=10``, ``k_null_nm_per_rad=0.5``,
    ``target_filter_per_tick=0.005``; IndustReal used 300 N/m and 50 N·m/rad.
    """

    k_trans_n_per_m: float = 1500.0
    """Translational stiffness K_t, N/m (isotropic)."""
    k_rot_nm_per_rad: float = 60.0
    """Rotational stiffness K_r, N·m/rad (isotropic)."""
    damping_ratio: float = 1.0
    """ζ in D = 2ζ√K (same for translation and rotation), dimensionless."""
    k_null_nm_per_rad: float = 0.5
    """Null-space joint stiffness k_ns, N·m/rad; its damping is 2√k_ns N·m·s/rad."""
    pinv_damping: float = 1e-3
    """λ of the damped pseudo-inverse used by the null-space projector. It only guards the solve:
    ``J^T (J J^T + λ² I)^-1 J`` is an orthogonal projector for λ → 0 at any conditioning, and a λ of
    the order of the Jacobian's small singular values (Franka's example controller uses 0.2) lets
    the null-space torque act on the task: 1.0 mm at grid (2, 8) with 0.2, 0.004 mm with 1e-3."""
    tau_rate_max_nm_s: float | None = 1000.0
    """Rate limit of the commanded torque (without bias), N·m/s; None disables it."""
    limit_torque: bool = True
    """Clip the total torque (with bias) to ±TAU_MAX_NM."""
    target_filter_per_tick: float = 1.0
    """First-order smoothing of the target per control tick, x_f ← a·x_d + (1 − a)·x_f.
    1.0 (default) disables it; the real example uses 0.005."""


class CartesianImpedance:
    """Cartesian impedance torque controller of a site of our Panda.

    Parameters
    ----------
    model : mujoco.MjModel
    site : str
        Controlled site (e.g. ``"flange"`` or a tool tip site).
    config : CartesianImpedanceConfig
    prefix : str
        Arm name prefix.
    q_null_rad : array_like, shape (7,), rad, optional
        Null-space reference; defaults to the configuration at :meth:`reset` (or the first
        :meth:`compute`).

    Notes
    -----
    ``compute`` needs ``site_xpos``, ``site_xmat``, ``cdof`` and ``qfrc_bias`` of the current state:
    call it after :func:`mujoco.mj_step1` (or :func:`mujoco.mj_forward`). The returned array is
    owned by the controller and overwritten by the next call.
    """

    def __init__(self, model: mujoco.MjModel, site: str = P.FLANGE_SITE,
                 config: CartesianImpedanceConfig = CartesianImpedanceConfig(), *,
                 prefix: str = "", q_null_rad=None):
        if not 0.0 < config.target_filter_per_tick <= 1.0:
            raise ValueError(f"target_filter_per_tick must be in (0, 1], got "
                             f"{config.target_filter_per_tick}")
        self.model = model
        self.config = config
        self.site_id = model.site(site).id
        self._dof, self._qpos, self._act = _arm_slices(model, prefix)
        self.dt_s = model.opt.timestep
        c = config
        self.k = np.array([c.k_trans_n_per_m] * 3 + [c.k_rot_nm_per_rad] * 3)
        self.d = damping_from_stiffness(self.k, c.damping_ratio)
        if np.any(self.k <= 0):
            raise ValueError(f"stiffness must be > 0, got {c.k_trans_n_per_m} N/m, "
                             f"{c.k_rot_nm_per_rad} N·m/rad")
        self.k_null = float(c.k_null_nm_per_rad)
        self.d_null = float(damping_from_stiffness(self.k_null, 1.0))
        self.lam2 = c.pinv_damping ** 2
        self.limiter = _TorqueLimiter(P.TAU_MAX_NM, c.tau_rate_max_nm_s, self.dt_s)
        self.q_null = None if q_null_rad is None else np.array(q_null_rad, dtype=float)
        # preallocated work arrays
        nv = model.nv
        self._jac = np.zeros((6, nv))
        self._jac_p, self._jac_r = self._jac[:3], self._jac[3:]
        self._J = np.zeros((6, 7))
        # when the arm is the whole model the Jacobian is used as is
        self._J_is_jac = nv == 7 and isinstance(self._dof, slice) and self._dof.start == 0
        self._JJt = np.zeros((6, 6))
        self._JT = (self._jac if self._J_is_jac else self._J).T  # a view, bound once
        self._eye_lam = self.lam2 * np.eye(6)
        self._quat = np.zeros(4)
        self._qinv = np.zeros(4)
        self._qerr = np.zeros(4)
        self._e = np.zeros(6)
        self._e_pos, self._e_rot = self._e[:3], self._e[3:]
        self._tmp7 = np.zeros(7)
        self._data = None
        self._v = np.zeros(6)
        self._f = np.zeros(6)
        self._tau0 = np.zeros(7)
        self._y = np.zeros(6)
        self._z = np.zeros(6)
        self._tau = np.zeros(7)
        self._tau_ns = np.zeros(7)
        self._xf = None
        self._qf = None
        # last commanded task wrench -K e - D x_dot at the site, world frame, N and N·m (a view)
        self.wrench = self._f

    def reset(self, data: mujoco.MjData | None = None, *, q_null_rad=None) -> None:
        """Forget the filter and rate-limiter state; set the null-space reference.

        Parameters
        ----------
        data : mujoco.MjData, optional
            If given, the null-space reference becomes its arm configuration (unless
            ``q_null_rad`` is given) and the rate limiter starts from zero commanded torque.
        q_null_rad : array_like, shape (7,), rad, optional
        """
        self.limiter.reset()
        self._xf = None
        self._qf = None
        if q_null_rad is not None:
            self.q_null = np.array(q_null_rad, dtype=float)
        elif data is not None:
            self.q_null = data.qpos[self._qpos].copy()

    def carried_state(self) -> dict:
        """What the controller carries from one tick to the next (copies): the rate limiter's last
        torque, the target filter and the null-space reference. :meth:`restore_state` puts it back,
        so that an episode can go on from a saved point bit for bit."""
        def cp(a):
            return None if a is None else np.array(a, dtype=float)
        return {"tau_prev": self.limiter.prev.copy(), "xf": cp(self._xf), "qf": cp(self._qf),
                "q_null": cp(self.q_null)}

    def restore_state(self, state: dict) -> None:
        """Put back what :meth:`carried_state` returned (copies are taken)."""
        self.limiter.prev[:] = state["tau_prev"]
        self._xf = None if state["xf"] is None else np.array(state["xf"], dtype=float)
        self._qf = None if state["qf"] is None else np.array(state["qf"], dtype=float)
        self.q_null = None if state["q_null"] is None else np.array(state["q_null"], dtype=float)

    def compute(self, data: mujoco.MjData, x_d_pos, x_d_quat, *, write_ctrl: bool = True):
        """Joint torques for the target pose.

        Parameters
        ----------
        data : mujoco.MjData
            Current state, after ``mj_step1``/``mj_forward``.
        x_d_pos : array_like, shape (3,), m
            Target site position, world frame.
        x_d_quat : array_like, shape (4,)
            Target site orientation (w, x, y, z), world frame.
        write_ctrl : bool
            Also write the torques into the arm motors' ``data.ctrl``.

        Returns
        -------
        tau : ndarray, shape (7,), N·m
            Total joint torque including ``qfrc_bias`` (owned by the controller).
        """
        if data is not self._data:
            self._bind(data)
        m, d = self.model, data
        qd, q = self._v_qvel, self._v_qpos
        if self.q_null is None:
            self.q_null = q.copy()

        # target smoothing (off when a == 1)
        a = self.config.target_filter_per_tick
        if a < 1.0:
            x_d_pos, x_d_quat = self._filter_target(x_d_pos, x_d_quat, a)

        # Jacobian (world frame) of the site, arm columns
        mujoco.mj_jacSite(m, d, self._jac_p, self._jac_r, self.site_id)
        if self._J_is_jac:
            J = self._jac
        else:
            J = self._J
            J[:] = self._jac[:, self._dof]

        # pose error, negated: -e = [x_d - x; -rotvec(q q_d^-1)] = [x_d - x; rotvec(q_d q^-1)]
        e = self._e
        np.subtract(x_d_pos, self._v_xpos, out=self._e_pos)
        quat, qinv = self._quat, self._qinv
        mujoco.mju_mat2Quat(quat, self._v_xmat)
        mujoco.mju_negQuat(qinv, quat)
        mujoco.mju_mulQuat(self._qerr, x_d_quat, qinv)
        if self._qerr[0] < 0.0:  # equals q.q_d < 0: flip the sign of q
            np.negative(self._qerr, out=self._qerr)
        mujoco.mju_quat2Vel(self._e_rot, self._qerr, 1.0)

        # task wrench F = -K e - D J qd
        f, v = self._f, self._v
        np.dot(J, qd, out=v)
        np.multiply(self.k, e, out=f)
        v *= self.d
        f -= v

        # null space: tau = J^T (F - z) + tau0, z = (J J^T + lam^2 I)^-1 J tau0
        tau0 = self._tau0
        np.subtract(self.q_null, q, out=tau0)
        tau0 *= self.k_null
        np.multiply(qd, self.d_null, out=self._tmp7)
        tau0 -= self._tmp7
        np.dot(J, self._JT, out=self._JJt)
        self._JJt += self._eye_lam
        mujoco.mju_cholFactor(self._JJt, 0.0)
        np.dot(J, tau0, out=self._y)
        mujoco.mju_cholSolve(self._z, self._JJt, self._y)
        np.subtract(f, self._z, out=self._y)
        tau = self._tau
        np.dot(self._y, J, out=tau)
        tau += tau0

        # rate limit the commanded torque (as the real robot sees it), add bias, clip
        self.limiter.rate_limit(tau)
        tau += self._v_bias
        if self.config.limit_torque:
            self.limiter.clip(tau)
        if write_ctrl:
            self._v_ctrl[:] = tau
        return tau

    def _bind(self, data):
        """Cache views into ``data`` (valid while ``data`` lives)."""
        self._data = data
        self._v_qvel = data.qvel[self._dof]
        self._v_qpos = data.qpos[self._qpos]
        self._v_bias = data.qfrc_bias[self._dof]
        self._v_xpos = data.site_xpos[self.site_id]
        self._v_xmat = data.site_xmat[self.site_id]
        self._v_ctrl = data.ctrl[self._act] if isinstance(self._act, slice) else None
        if self._v_ctrl is None:
            raise ValueError("arm motors must be consecutive actuators")
        for name in ("_v_qvel", "_v_qpos", "_v_bias"):
            if not np.shares_memory(getattr(self, name), data.qvel if name == "_v_qvel" else
                                    data.qpos if name == "_v_qpos" else data.qfrc_bias):
                raise ValueError("arm joints must have consecutive dofs")

    def _filter_target(self, x_d_pos, x_d_quat, a):
        if self._xf is None:
            self._xf = np.array(x_d_pos, dtype=float)
            self._qf = np.array(x_d_quat, dtype=float)
        else:
            self._xf += a * (np.asarray(x_d_pos) - self._xf)
            qt = np.asarray(x_d_quat, dtype=float)
            if np.dot(qt, self._qf) < 0.0:
                qt = -qt
            self._qf += a * (qt - self._qf)  # normalised lerp; exact enough at small a
            self._qf /= np.linalg.norm(self._qf)
        return self._xf, self._qf

    def site_pose(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """Current site position (m) and quaternion (w, x, y, z), world frame (copies)."""
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, data.site_xmat[self.site_id])
        return data.site_xpos[self.site_id].copy(), quat


# ----------------------------------------------------------------------------------------------
# Joint impedance
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class JointImpedanceConfig:
    """Gains and limits of :class:`JointImpedance`.

    The stiffness defaults are the real robot's joint impedance example gains.
    """

    k_nm_per_rad: tuple = (600.0, 600.0, 600.0, 600.0, 250.0, 150.0, 50.0)
    """Joint stiffness per joint, N·m/rad."""
    damping_ratio: float = 1.0
    """ζ in D = 2ζ√K, used when ``d_nm_s_per_rad`` is None."""
    d_nm_s_per_rad: tuple | None = None
    """Explicit joint damping per joint, N·m·s/rad (the real example uses 50 50 50 50 30 25 15);
    None derives it from the stiffness."""
    tau_rate_max_nm_s: float | None = 1000.0
    """Rate limit of the commanded torque (without bias), N·m/s; None disables it."""
    limit_torque: bool = True
    """Clip the total torque (with bias) to ±TAU_MAX_NM."""


class JointImpedance:
    """Joint-space impedance :math:`\\tau = K(q_d - q) + D(\\dot q_d - \\dot q) + \\tau_{bias}`.

    Parameters
    ----------
    model : mujoco.MjModel
    config : JointImpedanceConfig
    prefix : str
        Arm name prefix.
    """

    def __init__(self, model: mujoco.MjModel,
                 config: JointImpedanceConfig = JointImpedanceConfig(), *, prefix: str = ""):
        self.model = model
        self.config = config
        self._dof, self._qpos, self._act = _arm_slices(model, prefix)
        self.k = np.asarray(config.k_nm_per_rad, dtype=float)
        if self.k.shape != (7,):
            raise ValueError(f"k_nm_per_rad must have 7 entries, got {self.k.shape}")
        self.d = (damping_from_stiffness(self.k, config.damping_ratio)
                  if config.d_nm_s_per_rad is None
                  else np.asarray(config.d_nm_s_per_rad, dtype=float))
        self.limiter = _TorqueLimiter(P.TAU_MAX_NM, config.tau_rate_max_nm_s, model.opt.timestep)
        self._tau = np.zeros(7)
        self._tmp = np.zeros(7)

    def reset(self) -> None:
        """Forget the rate-limiter state."""
        self.limiter.reset()

    def compute(self, data: mujoco.MjData, q_d_rad, dq_d_rad_s=None, *, write_ctrl: bool = True):
        """Joint torques for a joint target.

        Parameters
        ----------
        data : mujoco.MjData
        q_d_rad : array_like, shape (7,), rad
        dq_d_rad_s : array_like, shape (7,), rad/s, optional
        write_ctrl : bool

        Returns
        -------
        tau : ndarray, shape (7,), N·m (owned by the controller)
        """
        tau = self._tau
        np.subtract(q_d_rad, data.qpos[self._qpos], out=tau)
        tau *= self.k
        if dq_d_rad_s is None:
            np.negative(data.qvel[self._dof], out=self._tmp)
        else:
            np.subtract(dq_d_rad_s, data.qvel[self._dof], out=self._tmp)
        self._tmp *= self.d
        tau += self._tmp
        self.limiter.rate_limit(tau)
        tau += data.qfrc_bias[self._dof]
        if self.config.limit_torque:
            self.limiter.clip(tau)
        if write_ctrl:
            data.ctrl[self._act] = tau
        return tau


# ----------------------------------------------------------------------------------------------
# Stepping helpers and reference trajectories
# ----------------------------------------------------------------------------------------------

def step_with(model: mujoco.MjModel, data: mujoco.MjData, controller: CartesianImpedance,
              x_d_pos, x_d_quat) -> np.ndarray:
    """One physics step with the controller evaluated at the current state.

    ``mj_step1`` (kinematics, bias), ``controller.compute``, ``mj_step2`` (integration).

    Returns
    -------
    tau : ndarray, shape (7,), N·m
    """
    mujoco.mj_step1(model, data)
    tau = controller.compute(data, x_d_pos, x_d_quat)
    mujoco.mj_step2(model, data)
    return tau


def min_jerk(t_s, duration_s: float):
    """Minimum-jerk blend :math:`s(t) = 10\\tau^3 - 15\\tau^4 + 6\\tau^5`, τ = clip(t/T, 0, 1).

    Parameters
    ----------
    t_s : float or ndarray, s
    duration_s : float, s

    Returns
    -------
    s : float or ndarray, in [0, 1]
    """
    if duration_s <= 0:
        raise ValueError(f"duration_s must be > 0, got {duration_s}")
    tau = np.clip(np.asarray(t_s, dtype=float) / duration_s, 0.0, 1.0)
    return tau ** 3 * (10.0 - 15.0 * tau + 6.0 * tau ** 2)
