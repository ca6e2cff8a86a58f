"""A quick physical model of the insertion: a point-mass plug with snap detents under an impedance spring.

Used by the unit tests and for choosing the hyper-parameters before the full MuJoCo scene exists
(on demonstration data only). It is honest physics, not a stub: every quantity comes out of the
integration of the equations below, and the episode obeys the same interface as the real runner,
``run_episode(config, policy, seed, *, duration_s, ...) -> EpisodeResult``.

Model
-----
The controlled point is a mass ``m`` pulled by the Cartesian impedance spring-damper towards the
commanded position, :math:`F_{imp} = K (x_c - x) - D \\dot x` with :math:`D = 2\\zeta\\sqrt{K m}`
(orientation is held exactly; gravity is compensated). Along the socket axis (depth ``u``, 0 at the
socket's top face) the plug's ridge is squeezed radially by :math:`c(u)`:

* zero above the entry, rising with the lead angle (:math:`dc/du = \\tan\\alpha`) to the undercut
  ``h`` on entering the bore;
* zero over the flat bottom of each groove (width ``groove_flat_mm``), with flanks of slope
  :math:`\\tan\\alpha` either side.

The ridge is a radial spring :math:`k_r`; its stored energy :math:`\\tfrac12 k_r c^2` gives the axial
force :math:`-k_r c\\, c'(u)` (resisting on a rising flank, pulling in on a falling one) and its
normal force :math:`k_r c` gives Coulomb friction :math:`\\mu k_r c`, integrated implicitly (stick or
slip decided per substep). :math:`k_r` is chosen so that the peak mating force equals the analytic
one of the stiffness level, :math:`k_r h(\\tan\\alpha + \\mu) = W` (:func:`poempel_cad.stiffness.
insertion_force_n`). The force therefore ramps up as the ridge climbs out of the bore entry or a
groove, drops by about half on the plateau (:math:`\\mu/(\\tan\\alpha+\\mu)`), and the wound-up spring
throws the plug forward into the next groove: the click.

Laterally the plug is caught by the entry chamfer when it arrives within ``capture_radius_mm`` of
the axis (a stiff centring spring from then on); otherwise it lands on the top face (a stiff wall at
``u = 0``) and stays there until the command brings it within reach. The plug's collar meets the socket face
(a stiff wall) ``bottom_extra_mm`` past the last groove.

Measured wrench: the force the robot exerts on the environment (the negative of the contact force
on the plug), as in the authors' ``ee_wrench_desired`` columns (pushing down reads negative F_z),
plus white sensor noise drawn from the episode's generator.

Outcome: a click is recorded when the ridge enters a groove's flat bottom; the plug is seated in
groove ``i`` at the end if it rests within the flat bottom or its flanks.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from poempel_cad.config import Config, decode
from poempel_cad.stiffness import insertion_force_n
from poempel_sim.episode_types import ClickEvent, EpisodeResult, Observation

from .geometry import TOY_HOME_M, TOY_PRE_INSERTION_M, SocketTarget, toy_pre_insertion_m, toy_socket_target

CONTROL_DT_S = 1e-3


@dataclass(frozen=True)
class ToyParams:
    """Constants of the 1-D model."""

    mass_kg: float = 1.0
    """Apparent mass of the plug and arm along any direction, kg."""
    k_imp_n_per_m: float = 1500.0
    """Translational impedance stiffness, N/m (the scene's controller default)."""
    damping_ratio: float = 1.0
    """ζ of the impedance damping."""
    undercut_mm: float = 0.15
    """Radial interference h of the ridge in the bore, mm (REFERENCE §3 worked numbers)."""
    lead_angle_deg: float = 30.0
    """Flank angle of ridge, bore entry and grooves, deg."""
    friction: float = 0.3
    """μ of the ridge on the bore (the MuJoCo scene's contact friction; TPU on PLA is 0.5–0.8)."""
    groove_flat_mm: float = 0.6
    """Width of each groove's flat bottom (ridge fully relaxed), mm."""
    capture_radius_mm: float = 1.0
    """Lateral misalignment the entry chamfer still catches, mm."""
    k_lateral_n_per_m: float = 2.0e4
    """Centring stiffness of the bore on the plug, N/m."""
    k_wall_n_per_m: float = 5.0e4
    """Stiffness of the top face and the bore bottom, N/m."""
    bottom_extra_mm: float = 0.3
    """Travel past the last groove's centre until the plug's collar meets the socket face, mm."""
    substeps: int = 5
    """Integration substeps per 1 ms control step."""
    sensor_noise_n: float = 0.3
    """Std of white noise on each measured force component, N."""


def _latch(u: float, depths: tuple, h: float, tan_a: float, half_flat: float) -> tuple[float, float]:
    """Radial squeeze c(u) (m) and its slope dc/du at depth u (m)."""
    if u <= 0.0:
        return 0.0, 0.0
    c, dc = u * tan_a, tan_a  # entry flank
    if c >= h:
        c, dc = h, 0.0
    for d in depths:
        z = abs(u - d) - half_flat
        if z <= 0.0:
            return 0.0, 0.0
        cz = z * tan_a
        if cz < c:
            c, dc = cz, (tan_a if u > d else -tan_a)
    return c, dc


def run_episode(config: str | Config, policy, seed: int, *, duration_s: float = 12.0,
                controller: str = "cartesian", sensor=None, params: ToyParams = ToyParams(),
                target: SocketTarget | None = None, home_m=TOY_HOME_M, start_from=None) -> EpisodeResult:
    """Run one episode of the 1-D model at 1 kHz.

    Parameters
    ----------
    config : str or Config
    policy : Policy
        Called every 1 ms with an :class:`Observation`; returns ``(pos_m, quat[, done])``.
    seed : int
        Seed of the episode's generator (sensor noise).
    duration_s : float, s
        Maximum duration (the policy may end earlier with ``done``).
    controller, sensor
        Accepted for signature compatibility with the MuJoCo runner; ignored.
    params : ToyParams
    target : SocketTarget, optional
        Socket geometry; default :func:`toy_socket_target`.
    home_m : sequence of 3 floats, m
        Start position. Where it lies on or beyond the socket's face plane (a horizontal socket
        seen from ``TOY_HOME_M``), the episode starts in front of the entry instead
        (:func:`toy_pre_insertion_m`): the face is an infinite wall here, and a plug behind it
        would start against kilonewtons.
    start_from : str, optional
        Start in front of that configuration's socket (:func:`toy_pre_insertion_m`), as the scene
        runner starts at its pre-insertion pose, so that the setups of one experiment share a start.
    """
    cfg = decode(config) if isinstance(config, str) else config
    tgt = target if target is not None else toy_socket_target(cfg)
    if start_from is not None:
        home_m = toy_pre_insertion_m(start_from)
    elif float((np.asarray(home_m, float) - np.asarray(tgt.entry_m, float)) @ np.asarray(tgt.axis, float)) >= 0.0:
        home_m = np.asarray(tgt.entry_m, float) - TOY_PRE_INSERTION_M * np.asarray(tgt.axis, float)
    rng = np.random.default_rng(seed)
    p = params
    m, K = p.mass_kg, p.k_imp_n_per_m
    D = 2.0 * p.damping_ratio * math.sqrt(K * m)
    h = p.undercut_mm * 1e-3
    tan_a = math.tan(math.radians(p.lead_angle_deg))
    k_r = insertion_force_n(cfg.stiffness_level) / (h * (tan_a + p.friction))
    half_flat = 0.5 * p.groove_flat_mm * 1e-3
    depths = tuple(tgt.groove_depths_m)
    bottom = depths[-1] + p.bottom_extra_mm * 1e-3
    cap2 = (p.capture_radius_mm * 1e-3) ** 2
    h_sub = CONTROL_DT_S / p.substeps

    # socket frame: axis and two lateral unit vectors
    ax = np.asarray(tgt.axis, float)
    e1 = np.cross(ax, [1.0, 0.0, 0.0] if abs(ax[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(ax, e1)
    R = np.stack([ax, e1, e2])  # rows: world -> socket frame
    entry = np.asarray(tgt.entry_m, float)

    x = R @ (np.asarray(home_m, float) - entry)  # [u, a, b]
    u, a, b = (float(v) for v in x)
    vu = va = vb = 0.0
    captured = False
    quat = np.asarray(tgt.quat, float).copy()
    n_max = int(round(duration_s / CONTROL_DT_S))
    T = np.zeros(n_max); CP = np.zeros((n_max, 3)); CQ = np.zeros((n_max, 4))
    AP = np.zeros((n_max, 3)); W = np.zeros((n_max, 6))
    clicks: list[ClickEvent] = []
    in_groove = [False] * len(depths)
    cmd_pos = np.asarray(home_m, float).copy()
    cmd_quat = quat.copy()
    f_meas = np.zeros(6)
    diverged, reason = False, ""
    n = 0
    for k in range(n_max):
        t = k * CONTROL_DT_S
        pos = entry + R.T @ np.array([u, a, b])
        vel = R.T @ np.array([vu, va, vb])
        obs = Observation(t, k, pos, quat.copy(), vel, f_meas.copy(), cmd_pos.copy(), cmd_quat.copy())
        obs.n_clicks = len(clicks)  # snaps so far (what the operator hears), as the scene runner gives
        out = policy(obs)
        done = len(out) > 2 and bool(out[2])
        cmd_pos = np.asarray(out[0], float).copy()
        cmd_quat = np.asarray(out[1], float).copy()
        if not np.all(np.isfinite(cmd_pos)) or np.abs(cmd_pos - entry).max() > 5.0:
            diverged, reason = True, f"commanded position {cmd_pos.tolist()} is not finite or > 5 m away"
            break
        uc, ac, bc = (float(v) for v in R @ (cmd_pos - entry))
        fc_u = fc_a = fc_b = 0.0  # contact force on the plug, socket frame (mean over substeps)
        for _ in range(p.substeps):
            fu = K * (uc - u) - D * vu
            fa = K * (ac - a) - D * va
            fb = K * (bc - b) - D * vb
            cu = ca = cb = 0.0
            if not captured and u >= 0.0:
                if a * a + b * b < cap2:
                    captured = True
                else:  # on the top face
                    cu = -p.k_wall_n_per_m * u - 2.0 * math.sqrt(p.k_wall_n_per_m * m) * vu
                    cu = min(cu, 0.0)
            if captured:
                if u < -1e-3:  # pulled back out of the socket
                    captured = False
                else:
                    ca = -p.k_lateral_n_per_m * a - 2.0 * math.sqrt(p.k_lateral_n_per_m * m) * va
                    cb = -p.k_lateral_n_per_m * b - 2.0 * math.sqrt(p.k_lateral_n_per_m * m) * vb
                    c, dc = _latch(u, depths, h, tan_a, half_flat)
                    cu = -k_r * c * dc
                    if u > bottom:
                        cu += min(0.0, -p.k_wall_n_per_m * (u - bottom) - 2.0 * math.sqrt(p.k_wall_n_per_m * m) * vu)
                    # implicit Coulomb friction on the axial motion
                    v_free = vu + h_sub * (fu + cu) / m
                    f_max = p.friction * k_r * c
                    dv_max = h_sub * f_max / m
                    if abs(v_free) <= dv_max:
                        fr = -v_free * m / h_sub
                    else:
                        fr = -math.copysign(f_max, v_free)
                    cu += fr
            vu += h_sub * (fu + cu) / m
            va += h_sub * (fa + ca) / m
            vb += h_sub * (fb + cb) / m
            u += h_sub * vu
            a += h_sub * va
            b += h_sub * vb
            fc_u += cu; fc_a += ca; fc_b += cb
        fc = R.T @ (np.array([fc_u, fc_a, fc_b]) / p.substeps)
        if not (math.isfinite(u) and math.isfinite(a) and math.isfinite(b)) or abs(u) > 5.0:
            diverged, reason = True, "plug state is not finite"
            break
        for i, d in enumerate(depths):
            inside = captured and abs(u - d) <= half_flat
            if inside and not in_groove[i]:
                clicks.append(ClickEvent(t + CONTROL_DT_S, i))
            in_groove[i] = inside
        f_meas = np.zeros(6)
        f_meas[:3] = -fc + rng.normal(0.0, p.sensor_noise_n, 3)
        T[k] = t; CP[k] = cmd_pos; CQ[k] = cmd_quat
        AP[k] = entry + R.T @ np.array([u, a, b]); W[k] = f_meas
        n = k + 1
        if done:
            break
    T, CP, CQ, AP, W = T[:n], CP[:n], CQ[:n], AP[:n], W[:n]
    seated = None
    if captured and not diverged:
        tol = half_flat + h / tan_a
        for i, d in enumerate(depths):
            if abs(u - d) <= tol:
                seated = i
    final = AP[-1] if n else np.asarray(home_m, float)
    err = float(np.linalg.norm(final - tgt.seated_pos_m))
    peak = float(np.linalg.norm(W[:, :3], axis=1).max()) if n else float("nan")
    return EpisodeResult(config=cfg.code, seed=int(seed), t_s=T, commanded_pos_m=CP, commanded_quat=CQ,
                         actual_pos_m=AP, actual_quat=np.tile(quat, (n, 1)), wrench_n=W, clicks=clicks,
                         seated_groove=seated, target_groove=cfg.target_groove, position_error_m=err,
                         peak_force_n=peak, diverged=diverged, divergence_reason=reason,
                         info={"model": "toy1d"})
