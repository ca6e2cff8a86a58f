"""Force sensing for our Panda: the flange force/torque sensor, a joint-torque wrench estimate
like the real robot's, and a sensor model (noise, bias, low-pass, delay).

Sign convention
---------------
All wrenches returned here follow the real robot's ``O_F_ext_hat_K``: the wrench that the robot
(its tool) exerts **on the environment**, i.e. the negative of the contact wrench acting on the
tool, expressed in the robot base frame (``link0``), torque about the given reference point.
Pressing the tool down onto a table therefore reads **negative** Fz. This is what users of the
robot observe: pulling the end effector along +z_K makes the reported z force go negative
(libfranka issue #26, https://github.com/frankarobotics/libfranka/issues/26, "swapped orientation of
the F_ext force components?"), and it matches the authors' FA-ProDMP demonstrations, where Fz falls
to about −26 N during a downward insertion. libfranka documents ``O_F_ext_hat_K`` as the "estimated
external wrench (force, torque) acting on stiffness frame, expressed relative to the base frame"
(``franka::RobotState``); the observed sign is that of the reaction.

MuJoCo side
-----------
A ``force``/``torque`` sensor on a site reads the wrench the parent body exerts on the site's body
(and its subtree), in the site frame, including the subtree's weight and inertial forces.
:class:`ToolWrenchSensor` removes the static weight of the tool subtree and rotates into the base
frame. :class:`JointTorqueWrenchEstimator` maps external joint torques (``qfrc_constraint`` of the
arm joints, or measured ones) to a wrench with
:math:`F = (J J^T + \\lambda^2 I)^{-1} J \\tau_{ext}`. MuJoCo's MJCF ``noise`` attribute does not
add noise: use :class:`SensorModel`.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from poempel_sim import panda as P


def _base_rotation(model, data, base_site_id):
    return data.site_xmat[base_site_id].reshape(3, 3)


class ToolWrenchSensor:
    """Wrench on the tool from the flange force/torque sensor, Franka sign, base frame.

    Parameters
    ----------
    model : mujoco.MjModel
    prefix : str
        Arm name prefix; the sensors ``flange_force``/``flange_torque`` on site ``flange`` and
        the base site ``base`` are looked up by name.
    ref_site : str, optional
        Full name of the site about which the torque is expressed (e.g. the plug tip); default
        the sensor site (the flange).
    compensate_weight : bool
        Remove the static weight of the flange subtree (tool) from the reading.

    Notes
    -----
    With :math:`f_s, \\tau_s` the sensor reading rotated into the world, m and c the tool subtree
    mass and CoM, p the sensor site and g the gravity vector, the wrench the tool exerts on the
    environment about p is (static balance of the tool)

    .. math:: F = f_s + m g, \\quad T = \\tau_s + (c - p) \\times m g .

    Inertial forces of an accelerating tool are not removed.
    """

    def __init__(self, model: mujoco.MjModel, *, prefix: str = "", ref_site: str | None = None,
                 compensate_weight: bool = True):
        self.model = model
        fs = model.sensor(f"{prefix}{P.FORCE_SENSOR}")
        ts = model.sensor(f"{prefix}{P.TORQUE_SENSOR}")
        if fs.type[0] != mujoco.mjtSensor.mjSENS_FORCE or ts.type[0] != mujoco.mjtSensor.mjSENS_TORQUE:
            raise ValueError("flange sensors must be a force and a torque sensor")
        if fs.objid[0] != ts.objid[0]:
            raise ValueError("force and torque sensors must share a site")
        self._f_adr = slice(fs.adr[0], fs.adr[0] + 3)
        self._t_adr = slice(ts.adr[0], ts.adr[0] + 3)
        self.site_id = int(fs.objid[0])
        self.body_id = int(model.site_bodyid[self.site_id])
        self.base_site_id = model.site(f"{prefix}{P.BASE_SITE}").id
        self.ref_site_id = None if ref_site is None else model.site(ref_site).id
        self.compensate_weight = compensate_weight
        self.tool_mass_kg = float(model.body_subtreemass[self.body_id])
        self._out = np.zeros(6)
        self._fw = np.zeros(3)
        self._tw = np.zeros(3)
        self._data = None

    def read(self, data: mujoco.MjData, out=None) -> np.ndarray:
        """Current wrench (needs sensor data and kinematics from the same forward pass).

        Returns
        -------
        wrench : ndarray, shape (6,), N and N·m
            Force and torque the tool exerts on the environment, base frame.
        """
        if data is not self._data:
            self._bind(data)
        fw, tw = self._fw, self._tw
        np.dot(self._v_R, self._v_f, out=fw)
        np.dot(self._v_R, self._v_t, out=tw)
        weight = self.compensate_weight and self.tool_mass_kg > 0.0
        if weight or self._v_r is not None:
            # the 3-vector arithmetic in Python floats: the same IEEE operations in the same
            # order as numpy's, without a call per operation
            p0, p1, p2 = self._v_p.tolist()
            t0, t1, t2 = tw.tolist()
            if weight:
                fw += self._mg
                c0, c1, c2 = self._v_com.tolist()
                t0, t1, t2 = _add_cross(t0, t1, t2, c0 - p0, c1 - p1, c2 - p2, *self._mg_list)
            if self._v_r is not None:
                # moment about the reference point r: T_r = T_p + (p - r) x F
                r0, r1, r2 = self._v_r.tolist()
                t0, t1, t2 = _add_cross(t0, t1, t2, p0 - r0, p1 - r1, p2 - r2, *fw.tolist())
            tw[0], tw[1], tw[2] = t0, t1, t2
        RbT = self._v_RbT
        if out is None:
            # np.dot: the bits of "@" (checked on 100,000 random 3 × 3 cases) at half its cost
            np.dot(RbT, fw, out=self._out_f)
            np.dot(RbT, tw, out=self._out_t)
            return self._out
        out[:3] = RbT @ fw
        out[3:] = RbT @ tw
        return out

    def _bind(self, data: mujoco.MjData) -> None:
        """Cache views into ``data`` and the model (valid while they live; they alias, not copy)."""
        self._data = data
        self._v_R = data.site_xmat[self.site_id].reshape(3, 3)
        self._v_f = data.sensordata[self._f_adr]
        self._v_t = data.sensordata[self._t_adr]
        self._v_p = data.site_xpos[self.site_id]
        self._v_com = data.subtree_com[self.body_id]
        self._v_g = self.model.opt.gravity
        self._mg = self.tool_mass_kg * self._v_g  # the tool's weight, N (gravity as at binding)
        self._mg_list = self._mg.tolist()
        self._out_f, self._out_t = self._out[:3], self._out[3:]
        self._v_r = None if self.ref_site_id is None else data.site_xpos[self.ref_site_id]
        self._v_RbT = _base_rotation(self.model, data, self.base_site_id).T


def _add_cross(t0, t1, t2, a0, a1, a2, b0, b1, b2):
    """t + a × b of 3-vectors given as Python floats, N·m (np.cross's axis handling cost ~40 µs
    per call at 1 kHz; each product and difference is the one np.cross computes)."""
    return t0 + (a1 * b2 - a2 * b1), t1 + (a2 * b0 - a0 * b2), t2 + (a0 * b1 - a1 * b0)


class JointTorqueWrenchEstimator:
    """External wrench at a site from external joint torques, like the real robot's estimate.

    .. math:: F_{env} = (J J^T + \\lambda^2 I)^{-1} J\\, \\tau_{ext}, \\qquad
              F = -F_{env}\\ \\text{(Franka sign)}

    Parameters
    ----------
    model : mujoco.MjModel
    site : str
        Full site name of the point the wrench refers to (flange or tool tip).
    prefix : str
        Arm name prefix.
    damping : float
        λ of the damped inverse (about 0.05).

    Notes
    -----
    By default τ_ext is the arm rows of ``qfrc_constraint`` (contacts, and joint limits if
    active). It includes contacts on any arm link, as on the real robot.
    """

    def __init__(self, model: mujoco.MjModel, site: str = P.FLANGE_SITE, *, prefix: str = "",
                 damping: float = 0.05):
        self.model = model
        self.site_id = model.site(site).id
        dofs = P.arm_dof_indices(model, prefix)
        self._dof = slice(dofs[0], dofs[0] + 7) if np.all(np.diff(dofs) == 1) else dofs
        self.base_site_id = model.site(f"{prefix}{P.BASE_SITE}").id
        self.lam2 = damping ** 2
        self._jac = np.zeros((6, model.nv))
        self._J = np.zeros((6, 7))
        self._A = np.zeros((6, 6))
        self._y = np.zeros(6)
        self._f = np.zeros(6)
        self._out = np.zeros(6)

    def estimate(self, data: mujoco.MjData, tau_ext_nm=None, out=None) -> np.ndarray:
        """Wrench estimate.

        Parameters
        ----------
        data : mujoco.MjData
        tau_ext_nm : array_like, shape (7,), N·m, optional
            External joint torques acting on the robot; default ``qfrc_constraint`` (arm rows).

        Returns
        -------
        wrench : ndarray, shape (6,), N and N·m
            Force and torque (about the site) the robot exerts on the environment, base frame.
        """
        out = self._out if out is None else out
        tau = data.qfrc_constraint[self._dof] if tau_ext_nm is None else np.asarray(tau_ext_nm)
        mujoco.mj_jacSite(self.model, data, self._jac[:3], self._jac[3:], self.site_id)
        J = self._J
        J[:] = self._jac[:, self._dof]
        np.dot(J, J.T, out=self._A)
        self._A[np.diag_indices(6)] += self.lam2
        mujoco.mju_cholFactor(self._A, 0.0)
        np.dot(J, tau, out=self._y)
        mujoco.mju_cholSolve(self._f, self._A, self._y)
        Rb = _base_rotation(self.model, data, self.base_site_id)
        out[:3] = -(Rb.T @ self._f[:3])
        out[3:] = -(Rb.T @ self._f[3:])
        return out


# ----------------------------------------------------------------------------------------------
# Sensor model
# ----------------------------------------------------------------------------------------------

def lowpass_coefficients(cutoff_hz: float, dt_s: float, order: int):
    """Butterworth low-pass by the bilinear transform with pre-warping.

    The discrete filter has exactly −3 dB (|H| = 1/√2) at ``cutoff_hz`` and unit DC gain.

    Parameters
    ----------
    cutoff_hz : float, Hz
        Must lie below the Nyquist frequency 1/(2 dt).
    dt_s : float, s
    order : {1, 2}

    Returns
    -------
    b, a : ndarray, shape (3,)
        Numerator and denominator (a[0] = 1) of :math:`H(z) = \\sum b_i z^{-i} / \\sum a_i z^{-i}`.
    """
    if order not in (1, 2):
        raise ValueError(f"order must be 1 or 2, got {order}")
    if not 0.0 < cutoff_hz < 0.5 / dt_s:
        raise ValueError(f"cutoff_hz must be in (0, {0.5 / dt_s}) Hz, got {cutoff_hz}")
    k = np.tan(np.pi * cutoff_hz * dt_s)  # pre-warped analogue cutoff times dt/2
    if order == 1:
        norm = 1.0 + k
        b = np.array([k, k, 0.0]) / norm
        a = np.array([1.0, (k - 1.0) / norm, 0.0])
    else:
        q = np.sqrt(2.0)
        norm = 1.0 + q * k + k * k
        b = np.array([k * k, 2 * k * k, k * k]) / norm
        a = np.array([1.0, 2 * (k * k - 1.0) / norm, (1.0 - q * k + k * k) / norm])
    return b, a


@dataclass(frozen=True)
class SensorModelConfig:
    """Imperfections of a measured signal (e.g. a wrench), applied per step.

    The measured value is ``delay(lowpass(x + bias + noise))``.
    """

    noise_std: float | tuple = 0.0
    """Standard deviation of white Gaussian noise per channel, signal units (N, N·m)."""
    bias: float | tuple = 0.0
    """Constant offset per channel, signal units."""
    bias_std: float | tuple = 0.0
    """Standard deviation of a random offset drawn per channel at each reset, signal units."""
    cutoff_hz: float | None = 30.0
    """Low-pass −3 dB frequency, Hz; None disables the filter."""
    order: int = 2
    """Butterworth order of the low-pass, 1 or 2."""
    dt_s: float = P.CONTROL_PERIOD_S
    """Sample period, s."""
    delay_steps: int = 0
    """Transport delay, whole samples."""


class SensorModel:
    """Noise, bias, low-pass and delay for an n-channel signal; reproducible from a seed.

    Parameters
    ----------
    config : SensorModelConfig
    n_channels : int
    seed : int or numpy.random.Generator
        Seed of ``np.random.default_rng`` (or a generator passed down from an episode).
    noise_block : int
        Draw the noise of this many samples at a time (an episode passes 1000: one call of the
        generator instead of one per step, about 1 µs). The values and their order are those of
        drawing one sample at a time, and :meth:`reset` draws the bias where it would have been
        drawn, so the measurements are the same. Only the generator's state after the last sample
        differs: with a block above 1, do not share the generator with anything else.

    Examples
    --------
    >>> sm = SensorModel(SensorModelConfig(noise_std=0.1), 6, seed=0)
    >>> y = sm.step(np.zeros(6))
    """

    def __init__(self, config: SensorModelConfig, n_channels: int, seed=0, *, noise_block: int = 1):
        if config.delay_steps < 0:
            raise ValueError(f"delay_steps must be >= 0, got {config.delay_steps}")
        if noise_block < 1:
            raise ValueError(f"noise_block must be >= 1, got {noise_block}")
        self.config = config
        self.n = int(n_channels)
        self.rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self._noise_std = np.broadcast_to(np.asarray(config.noise_std, dtype=float), (self.n,))
        self._bias0 = np.broadcast_to(np.asarray(config.bias, dtype=float), (self.n,))
        self._bias_std = np.broadcast_to(np.asarray(config.bias_std, dtype=float), (self.n,))
        if config.cutoff_hz is None:
            self.b = self.a = None
        else:
            self.b, self.a = lowpass_coefficients(config.cutoff_hz, config.dt_s, config.order)
        # per-step constants as Python floats and flags, so that step() looks nothing up
        self._noisy = bool(np.any(self._noise_std > 0))
        self._ba = None if self.b is None else tuple(float(c) for c in (*self.b, *self.a[1:]))
        self._z1 = np.zeros(self.n)
        self._z2 = np.zeros(self.n)
        self._zl1 = [0.0] * self.n   # the same filter state as Python floats (:meth:`_step_scalar`)
        self._zl2 = [0.0] * self.n
        self._std_list = self._noise_std.tolist()
        self._buf = np.zeros((config.delay_steps + 1, self.n))
        self._head = 0
        self._u = np.zeros(self.n)
        self._v = np.zeros(self.n)
        self._tmp = np.zeros(self.n)
        self._y = np.zeros(self.n)
        self.bias = np.zeros(self.n)
        self._block_len = int(noise_block)
        self._block = None          # noise drawn ahead, shape (block, n), or None
        self._block_used = 0
        self._block_state = None    # the generator's state before the block was drawn
        self.reset()

    def _noise(self) -> np.ndarray:
        """Standard normal noise of the next sample, shape (n,)."""
        if self._block_len == 1:
            return self.rng.standard_normal(self.n)
        if self._block is None or self._block_used == self._block_len:
            self._block_state = self.rng.bit_generator.state
            self._block = self.rng.standard_normal((self._block_len, self.n))
            self._block_used = 0
        row = self._block[self._block_used]
        self._block_used += 1
        return row

    def _return_unused_noise(self) -> None:
        """Put the generator where sample-by-sample drawing would have left it."""
        if self._block is not None:
            self.rng.bit_generator.state = self._block_state
            if self._block_used:
                self.rng.standard_normal((self._block_used, self.n))
            self._block = None

    def reset(self) -> None:
        """Zero the filter and delay line; draw a new random bias."""
        self._return_unused_noise()
        self._z1[:] = 0.0
        self._z2[:] = 0.0
        self._zl1[:] = [0.0] * self.n
        self._zl2[:] = [0.0] * self.n
        self._buf[:] = 0.0
        self._head = 0
        self.bias[:] = self._bias0
        if np.any(self._bias_std > 0):
            self.bias += self._bias_std * self.rng.standard_normal(self.n)

    def step(self, x) -> np.ndarray:
        """Measure one sample.

        Parameters
        ----------
        x : array_like, shape (n_channels,)
            True value at this step.

        Returns
        -------
        y : ndarray, shape (n_channels,)
            Measured value (owned by the model, overwritten by the next call).
        """
        if self._ba is not None and self.config.delay_steps == 0 and self.n <= 8:
            return self._step_scalar(x)
        u, tmp = self._u, self._tmp
        np.add(x, self.bias, out=u)
        if self._noisy:
            np.multiply(self._noise_std, self._noise(), out=tmp)
            u += tmp
        if self._ba is not None:
            # transposed direct form II biquad, per channel:
            #   v = b0 u + z1,  z1 <- (b1 u - a1 v) + z2,  z2 <- b2 u - a2 v
            # in place, each product and sum in the formula's order, so results are byte-identical
            # to evaluating it with temporaries
            b0, b1, b2, a1, a2 = self._ba
            v, z1, z2 = self._v, self._z1, self._z2
            np.multiply(u, b0, out=v)
            v += z1
            np.multiply(u, b1, out=z1)
            np.multiply(v, a1, out=tmp)
            z1 -= tmp
            z1 += z2
            np.multiply(u, b2, out=z2)
            np.multiply(v, a2, out=tmp)
            z2 -= tmp
            u[:] = v
        d = self.config.delay_steps
        if d == 0:
            self._y[:] = u
        else:
            self._buf[self._head] = u
            self._head = (self._head + 1) % (d + 1)
            self._y[:] = self._buf[self._head]  # the sample written d steps ago
        return self._y

    def _step_scalar(self, x) -> np.ndarray:
        """:meth:`step` of a filter without delay on a few channels, in Python floats: each
        product and sum of the numpy path in the same order (so the same bits), without the
        dozen ufunc calls that cost ~10 µs per sample."""
        b0, b1, b2, a1, a2 = self._ba
        zl1, zl2 = self._zl1, self._zl2
        xs = x.tolist() if type(x) is np.ndarray and x.dtype == np.float64 and x.shape == (self.n,) \
            else np.broadcast_to(np.asarray(x, dtype=float), (self.n,)).tolist()
        u = [xi + bi for xi, bi in zip(xs, self.bias.tolist())]
        if self._noisy:
            u = [ui + si * ni for ui, si, ni in zip(u, self._std_list, self._noise().tolist())]
        y = []
        for i, ui in enumerate(u):
            v = ui * b0 + zl1[i]
            zl1[i] = (ui * b1 - v * a1) + zl2[i]
            zl2[i] = ui * b2 - v * a2
            y.append(v)
        self._y[:] = y
        return self._y

    def apply(self, X) -> np.ndarray:
        """Measure a whole signal.

        Parameters
        ----------
        X : array_like, shape (n_steps, n_channels)

        Returns
        -------
        Y : ndarray, shape (n_steps, n_channels)
        """
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != self.n:
            raise ValueError(f"X must have shape (n_steps, {self.n}), got {X.shape}")
        Y = np.empty_like(X)
        for k in range(X.shape[0]):
            Y[k] = self.step(X[k])
        return Y
