"""Snap-fit physics: derived from the CAD model, and the rig insertion reproduces the analytic forces."""
import math

import numpy as np
import pytest

from poempel_cad import stiffness
from poempel_cad.config import Config
from poempel_sim import insertion_rig as ir
from poempel_sim import snapfit_physics as sp


@pytest.mark.parametrize("level", [0, 7, 15])
def test_physics_is_the_analytic_model(level):
    p = sp.snapfit_physics(level)
    assert p.n_latches * p.latch_stiffness_n_per_m == pytest.approx(stiffness.ridge_radial_stiffness_n_per_m(level))
    assert p.peak_force_n == pytest.approx(stiffness.insertion_force_n(level), rel=1e-12)
    assert p.drag_force_n == pytest.approx(stiffness.sliding_drag_n(level), rel=1e-12)
    assert p.solref == (2 * sp.TIMESTEP_S, 1.0)
    omega = math.sqrt(p.latch_stiffness_n_per_m / p.latch_armature_kg)
    assert omega == pytest.approx(2 * math.pi * sp.LATCH_FREQUENCY_HZ)
    # the contact-softness correction is small against the interference and positive
    off = p.spring_offset_m(30.0)
    assert 0 < off < 0.15 * p.interference_m


def test_contact_force_law_inverts():
    p = sp.snapfit_physics(7)
    r = p.flank_penetration_m(30.0)
    assert p.contact_force_n(r, 30.0) == pytest.approx(p.flank_normal_force_n() / sp.EDGE_CONTACT_POINTS, rel=1e-6)


def test_bad_arguments_raise():
    with pytest.raises(ValueError, match="n_latches"):
        sp.snapfit_physics(3, n_latches=2)
    with pytest.raises(ValueError, match="stiffness level"):
        sp.snapfit_physics(16)
    with pytest.raises(ValueError, match="impratio"):
        ir.build_rig(Config(stiffness_level=7), impratio=0.5)


def test_scenes_take_impratio_when_they_are_built(monkeypatch):
    """configure_options reads snapfit_physics.IMPRATIO when called (docs/static_friction_check.py
    sets it in its processes); an explicit argument wins."""
    assert ir.build_rig(Config(stiffness_level=7))[0].option.impratio == sp.IMPRATIO == 1.0
    monkeypatch.setattr(sp, "IMPRATIO", sp.IMPRATIO_RATE_INDEPENDENT)
    assert ir.build_rig(Config(stiffness_level=7))[0].option.impratio == 100.0
    assert ir.build_rig(Config(stiffness_level=7), impratio=3.0)[0].option.impratio == 3.0


def test_seated_groove():
    cfg = Config(groove_layout=2, target_groove=3)
    assert sp.seated_groove(7.5e-3, cfg) == 1
    assert sp.seated_groove(7.8e-3, cfg) == 1
    assert sp.seated_groove(6.2e-3, cfg) is None
    assert sp.seated_groove(12.5e-3, cfg) == 3


def test_click_detector_reports_release_in_a_groove():
    cfg = Config(groove_layout=2, target_groove=3)
    det = sp.ClickDetector(cfg)
    y = stiffness.radial_undercut_m()
    t = 0.0
    for depth, q in [(3e-3, -y)] * 200 + [(4.9e-3, 0.0)] * 200:
        t += 1e-3
        det.update(t, [q] * 8, depth)
    assert [g for _, g in det.events] == [0]


def _check(r: ir.InsertionResult):
    assert np.all(np.abs(r.peak_error) <= 0.25), r.peak_n
    assert min(r.click_drop) >= 0.40, r.click_drop
    assert abs(r.seated_error_m) <= 0.3e-3, r.seated_error_m
    assert r.clicks == tuple(range(len(r.click_drop)))


@pytest.fixture(scope="module")
def quick():
    return {lv: ir.analyse_insertion(ir.run_insertion(Config(stiffness_level=lv, groove_layout=2, target_groove=3)))
            for lv in (0, 7, 15)}


@pytest.mark.parametrize("level", [0, 7, 15])
def test_vertical_insertion_matches_analytic(quick, level):
    _check(quick[level])


def test_peak_rises_with_level(quick):
    peaks = [np.mean(quick[lv].peak_n) for lv in (0, 7, 15)]
    assert peaks == sorted(peaks) and peaks[0] < peaks[-1]


def test_horizontal_insertion_matches_analytic():
    _check(ir.analyse_insertion(ir.run_insertion(Config(stiffness_level=7, groove_layout=2, target_groove=3),
                                                 horizontal=True)))


# The rig is calibrated at 5 mm/s. A slow push holds the ridge against a flank for seconds, and
# then friction has to act as static friction: W is a quasi-static force, so it must not depend on
# the speed. The arm scene's firm plug meets its peaks at 0.4-1.5 mm/s (docs/simulation.md).
SLOW_M_S = 0.2e-3


def _slow_firm(impratio):
    cfg = Config(stiffness_level=15, groove_layout=2, target_groove=0)
    return ir.analyse_insertion(ir.run_insertion(cfg, speed_m_s=SLOW_M_S, impratio=impratio))


@pytest.mark.xfail(strict=True, reason="MuJoCo's soft friction at impratio 1 (the scenes' setting) lets the "
                   "pads creep over the flank under a slow push: the firm plug's peak is 15.9 N at 0.2 mm/s "
                   "against W = 40.5 N (41.2 N at 5 mm/s); docs/simulation.md, 'Rate dependence'")
def test_peak_does_not_depend_on_speed_with_the_scenes_friction():
    r = _slow_firm(sp.IMPRATIO)
    assert np.all(np.abs(r.peak_error) <= 0.05), r.peak_n


def test_peak_does_not_depend_on_speed_with_stiff_friction():
    """With the friction impedance 100× the normal one the slow push meets W (measured: 40.48 N
    against 40.51 N), and the calibration at 5 mm/s still holds."""
    assert np.all(np.abs(_slow_firm(sp.IMPRATIO_RATE_INDEPENDENT).peak_error) <= 0.02)
    _check(ir.analyse_insertion(ir.run_insertion(Config(stiffness_level=15, groove_layout=2, target_groove=3),
                                                 impratio=sp.IMPRATIO_RATE_INDEPENDENT)))


@pytest.mark.slow
@pytest.mark.parametrize("horizontal", [False, True])
def test_full_sweep(horizontal):
    results = ir.sweep(range(16), groove_layout=2, horizontal=(horizontal,))
    for r in results:
        _check(r)
    peaks = [np.mean(r.peak_n) for r in results]
    assert all(b > a for a, b in zip(peaks, peaks[1:]))
