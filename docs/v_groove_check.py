"""Does a preloaded V groove centre the seated ridge? (diagnosis only; insertion rig, not adopted)

A groove that presses the ridge from both flanks would centre a seated plug, as a ball detent
does, instead of leaving it anywhere in the parts' ±0.295 mm of free play. This script drives the
insertion rig's plug (configuration ``3A0077``, the soft plug, into its target groove) at 5 mm/s
to the groove depth plus an offset, then softens the drive to the arm's translational impedance
(``backends.SCENE_K_TRANS_N_PER_M``, 4000 N/m) held at that point for 1 s, and prints where the
crest rests and how far the pads are still pressed in. It does this for the parts' 0.8 mm groove
land and for a 0.05 mm land, a 45° V that stops the crest 0.025 mm short of free. The CAD refuses
a groove without free play, so this script bypasses that check and centres the V's land on the
groove depth, in its own process only. It writes nothing.
Session 19 ran it (docs/diagnosis.md, "A preloaded V groove")::

    python docs/v_groove_check.py
"""
from __future__ import annotations

import math

import mujoco
import numpy as np

HOLD_S = 1.0
SPEED_M_S = 5e-3
OFFSETS_MM = (-0.3, 0.0, 0.3, 0.6, 1.0)
LANDS_MM = (0.8, 0.05)


def _allow_preloaded_grooves() -> None:
    """Let the CAD build a groove narrower than the crest's free play (diagnosis only)."""
    from poempel_cad import socket as cad_socket
    from poempel_cad.params import PlugParams, SocketParams
    land, free_play = cad_socket.groove_land_mm, cad_socket.free_play_mm
    # the free play grows by half of any extra land (socket.free_play_mm), so it vanishes below:
    parts = SocketParams()
    no_play_land_mm = parts.groove_land_mm - 2.0 * free_play(parts)

    def centred_land(s, p=PlugParams()):
        return (0.5 * s.groove_land_mm,) * 2 if s.groove_land_mm <= no_play_land_mm else land(s, p)

    cad_socket.groove_land_mm = centred_land
    cad_socket.free_play_mm = lambda s, p=PlugParams(): (
        0.0 if s.groove_land_mm <= no_play_land_mm else free_play(s, p))
    cad_socket.validate = lambda *a, **k: None


def hold_after_push(code: str, land_mm: float, offset_mm: float) -> tuple[float, float, list]:
    """Push to the target groove's depth + ``offset_mm``, then hold there on the arm's spring.

    Returns the crest's final offset from the groove depth (mm), the pads' mean position as a
    fraction of the interference (0 free, -1 fully pressed in) and the grooves clicked into."""
    from poempel_cad.config import decode
    from poempel_cad.params import PlugParams, SocketParams
    from poempel_sim import exact_pieces as ep
    from poempel_sim import insertion_rig as ir
    from poempel_sim import snapfit_physics as sp
    from poempel_sim.experiments.backends import SCENE_K_TRANS_N_PER_M
    cfg = decode(code)
    socket = SocketParams(groove_land_mm=land_mm)
    spec, handles, phys = ir.build_rig(cfg, socket=socket)
    model = spec.compile()
    sp.compensate_contact_softness(model, handles, phys)
    data = mujoco.MjData(model)
    depth_m = cfg.groove_depths_mm[cfg.target_groove] * 1e-3
    stop_m = depth_m + offset_mm * 1e-3
    q0 = -(ep.plug_profile(cfg, PlugParams()).segments[-1][1] + ir.START_GAP_M)
    drive = model.jnt_qposadr[model.joint("drive").id]
    pads = np.array([model.jnt_qposadr[model.joint(j).id] for j in handles.latch_joints])
    act = model.actuator("drive").id
    data.qpos[drive] = data.ctrl[act] = q0
    mujoco.mj_forward(model, data)
    clicks = sp.ClickDetector(cfg, phys.interference_m, sp.TIMESTEP_S, socket=socket)
    n_push = int(math.ceil((stop_m - q0) / SPEED_M_S / sp.TIMESTEP_S))
    for i in range(n_push + int(round(HOLD_S / sp.TIMESTEP_S))):
        if i < n_push:
            data.ctrl[act] = min(q0 + SPEED_M_S * (i + 1) * sp.TIMESTEP_S, stop_m)
        elif i == n_push:  # the stiff servo becomes the arm's impedance, critically damped
            k = SCENE_K_TRANS_N_PER_M
            model.actuator_gainprm[act, 0], model.actuator_biasprm[act, 1] = k, -k
            model.actuator_biasprm[act, 2] = -2.0 * math.sqrt(k * ir.DRIVE_ARMATURE_KG)
        mujoco.mj_step(model, data)
        clicks.update(data.time, data.qpos[pads], data.qpos[drive])
    return ((float(data.qpos[drive]) - depth_m) * 1e3, float(np.mean(data.qpos[pads])) / phys.interference_m,
            [g for _, g in clicks.events])


def main() -> None:
    _allow_preloaded_grooves()
    for land in LANDS_MM:
        for off in OFFSETS_MM:
            rest, pads, clicked = hold_after_push("3A0077", land, off)
            print(f"groove land {land} mm, held {off:+.1f} mm from the groove depth: crest rests "
                  f"{rest:+.3f} mm, pads {pads:+.2f} of the interference, clicks into grooves {clicked}",
                  flush=True)


if __name__ == "__main__":
    main()
