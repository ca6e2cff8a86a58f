"""Tests of the flange wrench sensor, the joint-torque estimate and the sensor model."""

import mujoco
import numpy as np
import pytest

from poempel_sim import control as C
from poempel_sim import panda as P
from poempel_sim import sensing as S

TOOL_MASS_KG = 0.35
# at q_home the flange points straight down with its origin at z = 0.59028 m; the tip site is
# 0.08 m out along the flange z axis
TIP_Z_HOME_M = 0.59028 - 0.08


def make_tool_spec(table: bool = True) -> mujoco.MjSpec:
    """Arm with a 0.35 kg tool with an off-axis tip, optionally above a table touching the tip."""
    spec = P.panda_spec()
    tool = spec.body(P.FLANGE_BODY).add_body(name="tool")
    tool.add_geom(name="tool_body", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.02, 0.03, 0],
                  pos=[0, 0, 0.03], mass=0.3)
    tool.add_geom(name="tool_tip", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01, 0, 0],
                  pos=[0.01, 0.005, 0.07], mass=0.05)
    tool.add_site(name="tip", pos=[0.01, 0.005, 0.08])
    if table:
        spec.worldbody.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_BOX,
                                size=[0.1, 0.1, 0.05], pos=[0.3, 0.0, TIP_Z_HOME_M - 0.055])
    return spec


def _settle(model, data, ctl, offset_m, n_steps=2000, xfrc=None):
    x0, q0 = ctl.site_pose(data)
    for _ in range(n_steps):
        if xfrc is not None:
            data.xfrc_applied[model.body("tool").id] = xfrc
        C.step_with(model, data, ctl, x0 + offset_m, q0)
    mujoco.mj_forward(model, data)


@pytest.fixture
def held():
    m = make_tool_spec(table=False).compile()
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    mujoco.mj_forward(m, d)
    ctl = C.CartesianImpedance(m, "tip")
    ctl.reset(d)
    return m, d, ctl


def test_tool_weight_is_compensated(held):
    m, d, ctl = held
    _settle(m, d, ctl, np.zeros(3), n_steps=200)
    sensor = S.ToolWrenchSensor(m, ref_site="tip")
    assert sensor.tool_mass_kg == pytest.approx(TOOL_MASS_KG)
    np.testing.assert_allclose(sensor.read(d), 0.0, atol=1e-6)
    # without compensation the (world z-up) reading is the weight the flange holds up
    raw = S.ToolWrenchSensor(m, compensate_weight=False).read(d)
    np.testing.assert_allclose(raw[:3], [0, 0, TOOL_MASS_KG * 9.81], atol=1e-6)


def test_sign_with_known_applied_force(held):
    # the environment pushes the tool with +5 N x and +10 N z (at the tool CoM); Franka sign
    # reads the reaction: -5 N x and -10 N z
    m, d, ctl = held
    f_env = np.array([5.0, 0.0, 10.0])
    _settle(m, d, ctl, np.zeros(3), n_steps=2000, xfrc=np.r_[f_env, 0, 0, 0])
    sensor = S.ToolWrenchSensor(m)
    w = sensor.read(d)
    np.testing.assert_allclose(w[:3], -f_env, atol=1e-3)
    # torque about the flange: -(c - p) x f_env
    c = d.xipos[m.body("tool").id]
    p = d.site(P.FLANGE_SITE).xpos
    np.testing.assert_allclose(w[3:], -np.cross(c - p, f_env), atol=1e-3)


def test_push_on_table_sensor_and_estimate_agree():
    m = make_tool_spec(table=True).compile()
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    mujoco.mj_forward(m, d)
    ctl = C.CartesianImpedance(m, "tip")
    ctl.reset(d)
    _settle(m, d, ctl, np.array([0.0, 0.0, -0.01]))
    assert d.ncon >= 1
    w_s = S.ToolWrenchSensor(m, ref_site="tip").read(d).copy()
    w_e = S.JointTorqueWrenchEstimator(m, "tip").estimate(d).copy()
    # pressing down: the tool pushes the table down, Fz < 0, about K * 1 cm = 15 N minus the
    # penetration; measured -7.4 N (sensor) and -7.2 N (estimate)
    assert w_s[2] < -5.0
    np.testing.assert_allclose(w_s[:3], ctl.wrench[:3], atol=0.1)
    np.testing.assert_allclose(w_e[:3], w_s[:3], atol=0.5)
    assert np.all(np.abs(w_e[3:] - w_s[3:]) < 0.2)
    assert all(w.number == 0 for w in d.warning)


def test_estimate_recovers_known_wrench_from_joint_torques(held):
    m, d, ctl = held
    _settle(m, d, ctl, np.zeros(3), n_steps=10)
    est = S.JointTorqueWrenchEstimator(m, "tip", damping=1e-4)
    f_env = np.array([1.0, -2.0, 3.0, 0.1, -0.2, 0.05])
    qfrc = np.zeros(m.nv)
    mujoco.mj_applyFT(m, d, f_env[:3], f_env[3:], d.site("tip").xpos, m.body("tool").id, qfrc)
    w = est.estimate(d, tau_ext_nm=qfrc[P.arm_dof_indices(m)])
    np.testing.assert_allclose(w, -f_env, atol=1e-4)


def test_lowpass_minus_3db_point_and_dc_gain():
    for order in (1, 2):
        b, a = S.lowpass_coefficients(30.0, 1e-3, order)
        for f_hz, expected in ((0.0, 1.0), (30.0, 1 / np.sqrt(2))):
            z = np.exp(-1j * 2 * np.pi * f_hz * 1e-3 * np.arange(3))
            assert abs(np.dot(b, z) / np.dot(a, z)) == pytest.approx(expected, abs=1e-12)
        # the same in a simulated sine at the cutoff
        sm = S.SensorModel(S.SensorModelConfig(cutoff_hz=30.0, order=order), 1, seed=0)
        t = np.arange(4000) * 1e-3
        y = sm.apply(np.sin(2 * np.pi * 30.0 * t)[:, None])[:, 0]
        assert np.max(np.abs(y[2000:])) == pytest.approx(1 / np.sqrt(2), abs=2e-3)
    with pytest.raises(ValueError, match="cutoff_hz"):
        S.lowpass_coefficients(600.0, 1e-3, 2)


def test_first_order_step_response():
    # continuous 1 - exp(-t / tau), tau = 1/(2 pi fc); the bilinear filter leads by half a sample
    fc, dt = 30.0, 1e-3
    sm = S.SensorModel(S.SensorModelConfig(cutoff_hz=fc, order=1), 1, seed=0)
    y = sm.apply(np.ones((200, 1)))[:, 0]
    t = (np.arange(200) + 0.5) * dt
    np.testing.assert_allclose(y, 1 - np.exp(-t * 2 * np.pi * fc), atol=0.01)
    assert y[-1] == pytest.approx(1.0, abs=1e-9)


def test_delay_is_exact():
    sm = S.SensorModel(S.SensorModelConfig(cutoff_hz=None, delay_steps=7), 2, seed=0)
    x = np.random.default_rng(1).standard_normal((50, 2))
    y = sm.apply(x)
    np.testing.assert_array_equal(y[7:], x[:-7])
    np.testing.assert_array_equal(y[:7], 0.0)


def test_noise_and_bias_reproducible_by_seed():
    cfg = S.SensorModelConfig(noise_std=0.5, bias=(1.0, 2.0, 3.0), bias_std=0.2, cutoff_hz=None)
    x = np.zeros((20000, 3))
    y1 = S.SensorModel(cfg, 3, seed=42).apply(x)
    y2 = S.SensorModel(cfg, 3, seed=42).apply(x)
    y3 = S.SensorModel(cfg, 3, seed=43).apply(x)
    np.testing.assert_array_equal(y1, y2)
    assert not np.allclose(y1, y3)
    assert np.std(y1, axis=0) == pytest.approx([0.5] * 3, rel=0.03)
    np.testing.assert_allclose(np.mean(y1, axis=0), [1, 2, 3], atol=0.7)
    with pytest.raises(ValueError, match="shape"):
        S.SensorModel(cfg, 3, seed=0).apply(np.zeros((5, 2)))


def test_biquad_matches_the_difference_equation():
    # direct form I, y[k] = b0 x[k] + b1 x[k-1] + b2 x[k-2] - a1 y[k-1] - a2 y[k-2], written out
    # here: the model's per-sample Python-float filter must agree with it to rounding
    x = np.random.default_rng(7).standard_normal((3000, 6)) * [30, 30, 80, 2, 2, 1]
    for order in (1, 2):
        b, a = S.lowpass_coefficients(30.0, 1e-3, order)
        y_ref = np.zeros_like(x)
        for k in range(len(x)):
            acc = b[0] * x[k]
            if k >= 1:
                acc += b[1] * x[k - 1] - a[1] * y_ref[k - 1]
            if k >= 2:
                acc += b[2] * x[k - 2] - a[2] * y_ref[k - 2]
            y_ref[k] = acc
        y = S.SensorModel(S.SensorModelConfig(cutoff_hz=30.0, order=order), 6, seed=0).apply(x)
        np.testing.assert_allclose(y, y_ref, rtol=0, atol=1e-9 * np.abs(x).max())


def test_noise_drawn_in_blocks_is_the_noise_drawn_per_sample():
    # blocks only change how often the generator is called: the same measurements, also across a
    # reset in the middle of a block (the new bias is drawn where it would have been)
    cfg = S.SensorModelConfig(noise_std=(0.1, 0.2, 0.3, 0.01, 0.01, 0.02), bias_std=0.5, cutoff_hz=30.0)
    x = np.random.default_rng(5).standard_normal((2500, 6))
    runs = []
    for block in (1, 7, 1000):
        sm = S.SensorModel(cfg, 6, seed=np.random.default_rng(11), noise_block=block)
        y = [sm.step(xk).copy() for xk in x[:1234]]
        sm.reset()
        y += [sm.step(xk).copy() for xk in x[1234:]]
        runs.append((np.array(y), sm.bias.copy()))
    for y, bias in runs[1:]:
        np.testing.assert_array_equal(y, runs[0][0])
        np.testing.assert_array_equal(bias, runs[0][1])
    with pytest.raises(ValueError, match="noise_block"):
        S.SensorModel(cfg, 6, noise_block=0)
