"""Table I rendering and writing; the toy physics' documented behaviour."""
import json
import os
import signal

import numpy as np

from poempel_sim.experiments import toy1d
from poempel_sim.experiments.metrics import cell
import pytest

from poempel_sim.experiments import table
from poempel_sim.experiments.table import staged_directory, write_table1


def test_table_layout_and_placeholder(tmp_path):
    s = {"n": 7, "n_success": 7, "position_error_cm_mean": 0.123}
    summaries = {"replay": {m: s for m in ("CIC", "DMP", "ProMP", "ProDMP", "FA-ProDMP")}}
    paths = write_table1(summaries, tmp_path, {"model": "toy1d", "n_exec": 7, "config": "360077", "seed": 0},
                         notes={"power_plug": "not yet run: added by another issue"})
    md = paths["md"].read_text()
    assert "| Experiment | CIC | DMP | ProMP | ProDMP | FA-ProDMP |" in md
    assert "| 1. Demonstration replay | 0.12 ✓7/7 |" in md
    assert "4. Electrical power plug (not yet run: added by another issue)" in md
    assert paths["csv"].read_text().splitlines()[0] == "experiment,CIC,DMP,ProMP,ProDMP,FA-ProDMP"
    assert json.loads(paths["json"].read_text())["meta"]["model"] == "toy1d"
    assert not list(tmp_path.glob(".*.tmp"))
    assert cell({}) == "not yet run"
    assert cell({"n": 7, "n_success": 3, "position_error_cm_mean": 0.5}) == "0.50 3/7"
    assert cell({"n": 7, "n_success": 0, "position_error_cm_mean": 1.2}) == "1.20 ✗0/7"


def test_toy_force_drops_at_click():
    """Holding a constant deep command on a soft plug: force ramps up, drops at clicks."""
    from poempel_sim.experiments.geometry import toy_socket_target
    tg = toy_socket_target("360077")
    start = tg.point_at_depth(-0.002)

    def push(obs):
        depth = -0.002 + 0.008 * obs.t_s
        return tg.point_at_depth(depth), tg.quat, obs.t_s > 2.5

    ep = toy1d.run_episode("360077", push, 0, duration_s=3.0, home_m=start)
    f = np.abs(ep.wrench_n[:, :3] @ tg.axis)
    t = ep.t_s
    assert [c.groove for c in ep.clicks] == [0, 1, 2]
    # ramps up to the analytic mating force (toy1d sets k_r from it) within 5 sensor-noise std ...
    from poempel_cad.stiffness import insertion_force_n
    peak = f[t <= ep.clicks[0].time_s].max()
    assert abs(peak - insertion_force_n(3)) < 5 * toy1d.ToyParams().sensor_noise_n, peak
    # ... and drops by more than 40 % at each click (REFERENCE §5)
    for c in ep.clicks:
        before = f[(t > c.time_s - 0.05) & (t <= c.time_s)].max()
        after = f[(t > c.time_s) & (t < c.time_s + 0.02)].min()
        assert after < 0.6 * before, (c.groove, before, after)


def test_a_diverged_execution_is_a_recorded_failure():
    """``run_execution`` turns the scene's SimulationDiverged into a failed execution with its
    reason, and ``summarize`` averages errors and forces over the executions that did not diverge."""
    from poempel_sim.episode_types import SimulationDiverged
    from poempel_sim.experiments.geometry import toy_socket_target
    from poempel_sim.experiments.metrics import run_execution, summarize

    def hits_the_grid(cfg, policy, seed, **kw):
        raise SimulationDiverged(f"episode {cfg} seed {seed} (cartesian) diverged at t = 2.000 s: contact "
                                 "penetration 1.50 mm exceeds 1 mm (link6 / grid_plate)")

    tg = toy_socket_target("360077")

    def push(obs):  # down the bore to the target groove, then hold
        return tg.point_at_depth(min(-0.002 + 0.008 * obs.t_s, tg.target_depth_m)), tg.quat, obs.t_s > 4.0

    ep, bad = run_execution(hits_the_grid, "360077", push, 1, 5.0, method="CIC", experiment="force", seed=0, index=0)
    assert ep is None and bad.diverged and not bad.success and bad.position_error_cm is None
    assert "link6 / grid_plate" in bad.divergence_reason
    ep, good = run_execution(toy1d.run_episode, "360077", push, 1, 5.0, method="CIC", experiment="force",
                             seed=0, index=1)
    assert ep is not None and not good.diverged
    s = summarize([bad.to_dict(), good.to_dict()])
    assert (s["n"], s["n_success"], s["n_diverged"]) == (2, int(good.success), 1)
    assert s["position_error_cm_mean"] == good.position_error_cm
    assert s["peak_force_n_max"] == good.peak_force_n
    assert cell(summarize([bad.to_dict()] * 7)) == "diverged ✗0/7"


def _files(root):
    return {str(p.relative_to(root)): p.read_text() for p in root.rglob("*") if p.is_file()}


def test_a_staged_run_is_published_whole_and_replaces_its_subfolders(tmp_path):
    (tmp_path / "demos" / "force").mkdir(parents=True)
    (tmp_path / "demos" / "force" / "FA0077_7.csv").write_text("other seed\n")
    (tmp_path / "table1.md").write_text("earlier\n")
    (tmp_path / "notes.txt").write_text("the user's\n")
    with staged_directory(tmp_path) as stage:
        (stage / "table1.md").write_text("new\n")
        (stage / "demos" / "force").mkdir(parents=True)
        (stage / "demos" / "force" / "FA0077_3.csv").write_text("this seed\n")
        assert _files(tmp_path)["table1.md"] == "earlier\n"  # nothing is visible before the end
    assert _files(tmp_path) == {"table1.md": "new\n", "notes.txt": "the user's\n",
                                "demos/force/FA0077_3.csv": "this seed\n"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["demos", "notes.txt", "table1.md"]


def test_a_failed_staged_run_leaves_the_earlier_files(tmp_path):
    (tmp_path / "table1.md").write_text("earlier\n")
    with pytest.raises(KeyboardInterrupt):
        with staged_directory(tmp_path) as stage:
            (stage / "table1.md").write_text("half\n")
            (stage / "fig.png").write_bytes(b"\x89PNG")
            raise KeyboardInterrupt
    assert _files(tmp_path) == {"table1.md": "earlier\n"}
    assert [p.name for p in tmp_path.iterdir()] == ["table1.md"]


def test_a_ctrl_c_while_publishing_waits_until_every_file_is_in_place(tmp_path, monkeypatch):
    """The publish is one rename per file; a Ctrl-C between two of them used to leave the first
    file of the new run beside the second file of the old one."""
    for name in ("a.md", "b.md", "c.md"):
        (tmp_path / name).write_text("earlier\n")
    real, moved = table.replace_tree, []

    def replace_then_ctrl_c(src, dest):
        moved.append(dest.name)
        if len(moved) == 1:
            os.kill(os.getpid(), signal.SIGINT)  # Python would raise at the next bytecode
        return real(src, dest)

    monkeypatch.setattr(table, "replace_tree", replace_then_ctrl_c)
    with pytest.raises(KeyboardInterrupt):  # delivered once the last file is in place
        with staged_directory(tmp_path) as stage:
            for name in ("a.md", "b.md", "c.md"):
                (stage / name).write_text("new\n")
    assert moved == ["a.md", "b.md", "c.md"]
    assert _files(tmp_path) == {"a.md": "new\n", "b.md": "new\n", "c.md": "new\n"}
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_a_failed_staged_run_into_a_new_folder_leaves_no_folder(tmp_path):
    """A run that fails before publishing leaves no empty output folders it made itself, but keeps
    folders that were there before it or that something else filled meanwhile."""
    out = tmp_path / "results" / "experiments"
    with pytest.raises(RuntimeError):
        with staged_directory(out) as stage:
            (stage / "table1.md").write_text("half\n")
            raise RuntimeError("demonstrations failed")
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(RuntimeError):
        with staged_directory(out) as stage:
            (tmp_path / "results" / "theirs.txt").write_text("someone else's\n")
            raise RuntimeError("demonstrations failed")
    assert _files(tmp_path) == {"results/theirs.txt": "someone else's\n"}


@pytest.mark.parametrize("ramp_s, in_hold", [(4.0, False), (0.1, True)])
def test_a_click_after_the_plan_has_ended_is_counted_as_seated_in_the_hold(ramp_s, in_hold):
    """On the toy socket the plug lags its command. A plan that ramps to 4 mm past the target
    groove in 4 s has the plug click on the way; one that gets there in 0.1 s ends long before the
    plug, which must travel 13 mm over two ridges, can arrive, so the click comes while the plan's
    end is held."""
    from poempel_sim.experiments import methods as M
    from poempel_sim.experiments.geometry import toy_socket_target
    from poempel_sim.experiments.metrics import execution_metrics, summarize
    tg = toy_socket_target("360077")
    depth = np.linspace(-0.002, tg.target_depth_m + 0.004, int(round(ramp_s / M.DT_S)) + 1)
    policy = M.PlanPolicy(np.array([tg.point_at_depth(d) for d in depth]), tg.quat, settle_s=2.0)
    assert policy.plan_end_s == pytest.approx(ramp_s)
    ep = toy1d.run_episode("360077", policy, 0, duration_s=10.0)
    m = execution_metrics(ep, policy, method="CIC", experiment="force", seed=0, index=0)
    assert m.success and (m.time_to_insertion_s > ramp_s) == in_hold and m.clicked_in_hold is in_hold
    assert summarize([m.to_dict()])["n_seated_in_hold"] == int(in_hold)
    # a policy that does not say when its plan ends (a user's method) is not judged
    m = execution_metrics(ep, lambda obs: None, method="mine", experiment="force", seed=0, index=0)
    assert m.clicked_in_hold is None and summarize([m.to_dict()])["n_seated_in_hold"] == 0


def test_traces_name_the_rows_they_belong_to():
    """A diverged execution has no trace, so each trace carries its row's index."""
    from poempel_sim.episode_types import SimulationDiverged
    from poempel_sim.experiments.geometry import toy_socket_target
    from poempel_sim.experiments.operator import Operator
    from poempel_sim.experiments.protocol import run_experiment

    calls = []

    def second_execution_diverges(cfg, policy, seed, **kw):
        if not isinstance(policy, Operator):
            calls.append(seed)
            if len(calls) == 2:
                raise SimulationDiverged(f"episode {cfg} seed {seed} diverged at t = 1.000 s: NaN in the state")
        return toy1d.run_episode(cfg, policy, seed, **kw)

    run = run_experiment("replay", "360077", 0, second_execution_diverges, toy_socket_target, methods=("CIC",),
                         n_demos=2, n_exec=4, keep_traces=True, reuse_open_loop=False)
    rows, traces = run.rows["CIC"], run.traces["CIC"]
    assert [r["diverged"] for r in rows] == [False, True, False, False]
    assert [tr["index"] for tr in traces] == [r["index"] for r in rows if not r["diverged"]] == [0, 2, 3]
