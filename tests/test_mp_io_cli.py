"""Demonstration I/O, model files and the ``poempel mp`` commands."""
import json

import numpy as np
import pytest
from click.testing import CliRunner

from faprodmp import FAProDMP, ProDMP, ProMP, load_demo_csv, load_demos, load_model, resample, save_model
from faprodmp.cli import COMMANDS, mp

from mp_helpers import require_demos

HEADER = (",ee_pos_x,ee_pos_y,ee_pos_z,ee_quat_a,ee_quat_b,ee_quat_c,ee_quat_d,ee_wrench_desired_x,"
          "ee_wrench_desired_y,ee_wrench_desired_z,ee_wrench_desired_torque_x,ee_wrench_desired_torque_y,"
          "ee_wrench_desired_torque_z")


def _write_demo(path, n=50, seed=0, header=HEADER, bad_row=None):
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 1, n)
    rows = [header]
    for i, ti in enumerate(t):
        vals = [ti, 0.5 + 0.01 * ti, 0.05, 0.37 - 0.1 * ti + 0.001 * rng.normal(), 1, 0, 0, 0,
                rng.normal(), rng.normal(), -20 * ti + rng.normal(), 0, 0, 0]
        row = ",".join(f"{v:.9g}" for v in vals)
        rows.append("0.5,abc" if bad_row == i else row)
    path.write_text("\n".join(rows) + "\n")
    return path


def test_load_demo_csv_columns_and_resample(tmp_path):
    p = _write_demo(tmp_path / "d.csv")
    t, Y = load_demo_csv(p, ["ee_pos_z"], ["ee_wrench_desired_z"])
    assert Y.shape == (50, 2) and t[0] == 0 and t[-1] == 1
    tn, Yn = resample(t, Y, 200)
    assert Yn.shape == (200, 2)
    np.testing.assert_allclose(Yn[[0, -1]], Y[[0, -1]])
    # a linear signal is resampled exactly
    _, lin = resample(t, np.column_stack([3 * t + 1]), 137)
    np.testing.assert_allclose(lin[:, 0], 3 * np.linspace(0, 1, 137) + 1, atol=1e-12)


def test_load_real_demos():
    T, Y = load_demos(require_demos(), 1000)
    assert Y.shape == (10, 1000, 6) and np.all(np.isfinite(Y))


@pytest.mark.parametrize("case,message", [
    ("missing", "missing column 'ee_wrench_desired_z'"),
    ("malformed", "malformed CSV"),
    ("empty", "empty file or no header row"),
])
def test_bad_csv_one_line_value_error(tmp_path, case, message):
    p = tmp_path / "bad.csv"
    if case == "missing":
        _write_demo(p, header=HEADER.replace("ee_wrench_desired_z,", "ee_wrench_other,"))
    elif case == "malformed":
        _write_demo(p, bad_row=7)
    else:
        p.write_text("")
    with pytest.raises(ValueError) as exc:
        load_demo_csv(p)
    assert message in str(exc.value) and str(p) in str(exc.value) and "\n" not in str(exc.value)


@pytest.mark.parametrize("kind", ["ProDMP", "ProMP", "FAProDMP"])
def test_save_load_round_trip(tmp_path, kind):
    T = np.linspace(0, 1, 301)
    rng = np.random.default_rng(0)
    Y = np.stack([np.column_stack([np.sin(T * (2 + 0.1 * rng.normal())), T * rng.normal(1, .1),
                                   -10 * T * rng.normal(1, .2)]) for _ in range(5)])
    m = {"ProDMP": lambda: ProDMP(3, n_basis=10, cov_floor=[1e-8, 1e-8, 1e-2]),
         "ProMP": lambda: ProMP(3, n_basis=10),
         "FAProDMP": lambda: FAProDMP(2, 1, force_names=["z"], force_noise=2.5, n_basis=10)}[kind]()
    m.fit(T, Y)
    path = save_model(m, tmp_path / "sub" / "m.npz")
    assert [q.name for q in path.parent.iterdir()] == ["m.npz"]  # no temp file left behind
    r = load_model(path)
    assert type(r) is type(m) and r.hyper_parameters() == m.hyper_parameters()
    np.testing.assert_array_equal(r.mean(T), m.mean(T))
    np.testing.assert_array_equal(r.cov(T[::50]), m.cov(T[::50]))
    if kind == "FAProDMP":
        assert r.force_noise.tolist() == [2.5] and r.force_names == ["z"]


def test_load_model_errors(tmp_path):
    with pytest.raises(ValueError, match="no such model file"):
        load_model(tmp_path / "nope.npz")
    (tmp_path / "junk.npz").write_text("junk")
    with pytest.raises(ValueError, match="not a faprodmp model file"):
        load_model(tmp_path / "junk.npz")


# ---------------------------------------------------------------------- CLI
@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    out = d / "model.npz"
    res = CliRunner().invoke(mp, ["fit", "--demos", str(require_demos()), "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "worst position RMSE" in res.output
    return out


def test_commands_registered():
    assert mp in COMMANDS
    for args in (["--help"], ["fit", "--help"], ["condition", "--help"], ["plot", "--help"]):
        res = CliRunner().invoke(mp, args)
        assert res.exit_code == 0 and "Usage" in res.output


def test_cli_condition_and_plot(fitted, tmp_path):
    out = tmp_path / "c.json"
    res = CliRunner().invoke(mp, ["condition", str(fitted), "--t", "0.75", "--force", "z=-30",
                                  "--force-noise", "1e-4", "--out", str(out)])
    assert res.exit_code == 0, res.output
    doc = json.loads(out.read_text())
    k = doc["times"].index(0.75)
    assert abs(doc["mean"][k][doc["names"].index("force_z")] + 30) < 0.05
    png = tmp_path / "fig.png"
    res = CliRunner().invoke(mp, ["plot", str(fitted), "--out", str(png), "--condition-force", "z=-30",
                                  "--t", "0.75"])
    assert res.exit_code == 0, res.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    cm = tmp_path / "cond.npz"
    res = CliRunner().invoke(mp, ["condition", str(fitted), "--t", "0.5", "--force", "x=2", "--out", str(cm)])
    assert res.exit_code == 0 and isinstance(load_model(cm), FAProDMP)


def _one_line_error(res, *needles):
    assert res.exit_code != 0
    assert res.exception is None or isinstance(res.exception, SystemExit)
    assert "Traceback" not in res.output
    lines = [ln for ln in res.output.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("Error:"), res.output
    for n in needles:
        assert n in lines[0], lines[0]


def test_cli_bad_inputs_one_line(tmp_path, fitted):
    run = CliRunner().invoke
    # malformed CSV
    d1 = tmp_path / "malformed"
    d1.mkdir()
    _write_demo(d1 / "a.csv")
    _write_demo(d1 / "b.csv", bad_row=3)
    _one_line_error(run(mp, ["fit", "--demos", str(d1), "--out", str(tmp_path / "m.npz")]),
                    "b.csv", "malformed CSV")
    # missing column
    d2 = tmp_path / "missing"
    d2.mkdir()
    _write_demo(d2 / "a.csv")
    _write_demo(d2 / "b.csv", header=HEADER.replace("ee_pos_y", "ee_pos_q"))
    _one_line_error(run(mp, ["fit", "--demos", str(d2), "--out", str(tmp_path / "m.npz")]),
                    "b.csv", "missing column 'ee_pos_y'")
    # too few demos
    d3 = tmp_path / "one"
    d3.mkdir()
    _write_demo(d3 / "a.csv")
    _one_line_error(run(mp, ["fit", "--demos", str(d3), "--out", str(tmp_path / "m.npz")]),
                    "need at least 2")
    # no such directory, bad model, bad assignment, unknown dim
    _one_line_error(run(mp, ["fit", "--demos", str(tmp_path / "nope"), "--out", str(tmp_path / "m.npz")]),
                    "no such file or directory")
    _one_line_error(run(mp, ["condition", str(tmp_path / "none.npz"), "--t", "0.7", "--force", "z=-3"]),
                    "no such model file")
    _one_line_error(run(mp, ["condition", str(fitted), "--t", "0.7", "--force", "z-3"]), "NAME=VALUE")
    _one_line_error(run(mp, ["condition", str(fitted), "--t", "0.7", "--force", "w=-3"]), "unknown force")
    _one_line_error(run(mp, ["condition", str(fitted), "--t", "0.7", "--force", "z=abc"]), "not a number")
    _one_line_error(run(mp, ["condition", str(fitted), "--t", "3", "--force", "z=-3"]), "outside the movement")
    _one_line_error(run(mp, ["plot", str(fitted), "--out", str(tmp_path / "f.png"),
                             "--condition-force", "z=-30"]), "need --t")
    assert not (tmp_path / "m.npz").exists()
