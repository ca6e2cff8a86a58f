"""Power-plug task, simulation side: contact springs from the CAD, the builders and the slow rig."""
import mujoco
import pytest

from poempel_cad import contact_spring as cs
from poempel_cad.config import decode
from poempel_sim import powerplug_physics as pph


def _check(lv, horizontal=False):
    tr = pph.run_insertion(decode(f"{lv:X}30077"), horizontal=horizontal)
    an = cs.insertion_force_n(lv)
    assert tr.peak_force_n == pytest.approx(an, rel=0.25), (lv, tr.peak_force_n, an)
    assert tr.seated and abs(tr.final_depth_m - pph.full_depth_m()) <= 0.5e-3
    return tr


@pytest.mark.parametrize("lv", [0, 15])
def test_force_bar_subset(lv):
    _check(lv)


@pytest.mark.slow
@pytest.mark.parametrize("lv", range(16))
def test_force_bar_all_levels(lv):
    _check(lv)


@pytest.mark.slow
def test_horizontal_socket():
    _check(7, horizontal=True)


def test_physics_from_cad():
    ph = pph.powerplug_physics(9)
    assert ph.spring_stiffness_n_per_m == pytest.approx(cs.spring_stiffness_n_per_m(9))
    assert ph.peak_force_n == pytest.approx(cs.insertion_force_n(9))
    assert ph.drag_force_n == pytest.approx(cs.drag_force_n(9))


def test_seated_semantics():
    assert pph.seated(0.019) and pph.seated(0.0186) and not pph.seated(0.0184)


def test_builders_in_a_fresh_scene():
    cfg = decode("A30077")
    spec = mujoco.MjSpec()
    pph.configure_options(spec)
    sock = spec.worldbody.add_body(name="holder", pos=[0.5, 0, 0.1])
    sh = pph.add_powerplug_socket(sock, cfg, spec=spec, prefix="s_")
    plug = spec.worldbody.add_body(name="tool", pos=[0.5, 0, 0.15], quat=[0, 1, 0, 0])
    plug.add_freejoint()
    ph = pph.add_powerplug_plug(plug, cfg, spec=spec, prefix="s_")
    model = spec.compile()
    pph.compensate_contact_softness(model, sh, pph.powerplug_physics(10), plug_body="tool")
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    # plug face 50 mm above the floor, pins pointing down → depth = 19 − 50 mm
    assert pph.insertion_depth_m(model, data, prefix="s_") == pytest.approx(0.019 - 0.05, abs=1e-9)
    for _ in range(50):
        mujoco.mj_step(model, data)
    assert not any(w.number for w in data.warning)
    assert len(sh.contact_joints) == 4 and ph.mass_kg > 0.005
