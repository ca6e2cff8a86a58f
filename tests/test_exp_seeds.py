"""Table I at many seeds (poempel experiments --seeds), on the quick 1-D model."""
import json

import mujoco
import numpy as np
import pytest
from click.testing import CliRunner

from poempel_sim.cli import main
from poempel_sim.experiments import seeds as S
from poempel_sim.experiments.cli import _experiments_impl

QUICK = ["--model", "toy1d", "--config", "360077", "--rows", "replay", "--executions", "1", "--demos", "2",
         "--quiet"]


@pytest.mark.parametrize("text, expected", [
    ("0", [0]), ("0,1,2", [0, 1, 2]), ("2000-2003", [2000, 2001, 2002, 2003]), ("5, 0-2 ,9", [5, 0, 1, 2, 9]),
    ("7-7", [7]),
])
def test_seed_lists_and_ranges(text, expected):
    assert S.parse_seeds(text) == expected


@pytest.mark.parametrize("text, message", [
    ("", "is invalid"), ("a", "is invalid"), ("3-1", "is invalid"), ("-1", "is invalid"), ("1,,2", "is invalid"),
    ("1-", "is invalid"), ("0-1,1", "repeats seed 1"), ("0-1000", "more than 1000 seeds"),
])
def test_bad_seed_lists_are_one_line_errors(text, message):
    with pytest.raises(ValueError, match=message) as e:
        S.parse_seeds(text)
    assert "\n" not in str(e.value)


def _table(seed, errors, successes, n=7):
    """A table1.json of one experiment ("force") with the given mean errors (cm) and successes."""
    return {"meta": {"seed": seed}, "cells": {},
            "summaries": {"force": {m: {"n": n, "n_success": successes[m], "position_error_cm_mean": errors[m]}
                                    for m in errors}}}


def test_the_summary_counts_and_ratios_by_hand():
    methods = ("CIC", "DMP", "ProMP", "ProDMP", "FA-ProDMP")
    tables = {
        # FA 0.02 against the best baseline DMP 0.10: 0.2, on the bar
        10: _table(10, dict(zip(methods, (0.30, 0.10, 0.50, 0.40, 0.02))), dict(zip(methods, (3, 4, 0, 0, 7)))),
        # FA 0.06 against CIC 0.12: 0.5
        11: _table(11, dict(zip(methods, (0.12, 0.20, 0.50, 0.40, 0.06))), dict(zip(methods, (6, 2, 0, 0, 5)))),
    }
    s = S.summarize_seeds(tables)
    assert s["seeds"] == [10, 11] and list(s["experiments"]) == ["force"]
    fa = s["experiments"]["force"]["methods"]["FA-ProDMP"]
    assert fa["successes"] == [7, 5] and fa["total"] == 12 and fa["seeds_all_but_one"] == 1
    assert fa["position_error_cm_mean"] == pytest.approx(0.04)
    assert s["experiments"]["force"]["methods"]["CIC"]["seeds_all_but_one"] == 1  # 6 of 7 counts
    r = s["experiments"]["force"]["ratio"]
    assert r["best_baseline"] == ["DMP", "CIC"]
    assert r["per_seed"] == pytest.approx([0.2, 0.5]) and r["median"] == pytest.approx(0.35)
    assert r["seeds_at_most_bar"] == 1
    md = S.render_summary(s)
    assert "| 2. Vertical force adaptation | FA-ProDMP | 7 5 | 12/14 | 1/2 | 0.040 | 0 | 1/2 |" in md
    # two of seed 10's seven seats clicked in the hold: before it, 5 of 7, so no seed has ≤ 1 failure
    tables[10]["summaries"]["force"]["FA-ProDMP"]["n_seated_in_hold"] = 2
    fa = S.summarize_seeds(tables)["experiments"]["force"]["methods"]["FA-ProDMP"]
    assert fa["seated_in_hold"] == [2, 0] and fa["total_in_hold"] == 2 and fa["seeds_all_but_one_before_hold"] == 0
    assert fa["seeds_all_but_one"] == 1
    # over both seeds: FA 0.04 cm against DMP's (0.10 + 0.20) / 2 = 0.15 cm (CIC: 0.21 cm)
    assert s["experiments"]["force"]["pooled_ratio"]["best_baseline"] == "DMP"
    assert s["experiments"]["force"]["pooled_ratio"]["ratio"] == pytest.approx(0.04 / 0.15)
    assert "| 2. Vertical force adaptation | 0.35 | 0.20–0.50 | 1/2 | CIC 1, DMP 1 | – | 0.27 (DMP) |" in md
    # the replay bound: CIC's draws of the test setup's own demonstrations over the best baseline
    own = {"config": "FA0077", "drawn_demo_config": "FA0077"}
    other = {"config": "FA0077", "drawn_demo_config": "3A0077"}
    executions = {10: {"force": {"CIC": [dict(own, position_error_cm=0.02), dict(own, position_error_cm=0.04),
                                         dict(other, position_error_cm=0.9)]}},
                  11: {"force": {"CIC": [dict(other, position_error_cm=0.3)]}}}  # drew none of its own
    rb = S.summarize_seeds(tables, executions)["experiments"]["force"]["replay_bound"]
    assert rb["own_demo_error_cm"][0] == pytest.approx(0.03) and rb["own_demo_error_cm"][1] is None
    assert rb["per_seed"][0] == pytest.approx(0.3) and rb["seeds"] == 1 and rb["seeds_at_most_bar"] == 0


def test_each_seed_is_the_table_of_that_seed_alone_and_the_summary_reads_them(tmp_path):
    r = CliRunner().invoke(main, ["experiments", *QUICK, "--seeds", "3,1", "--workers", "1",
                                  "--out", str(tmp_path / "many")])
    assert r.exit_code == 0, r.output
    _experiments_impl("360077", str(tmp_path / "one"), "toy1d", 1, 1, 2, True, "replay")
    for name in ("table1.json", "table1.md", "replay_executions.json", "replay_traces.json"):
        assert (tmp_path / "many" / "seed1" / name).read_bytes() == (tmp_path / "one" / name).read_bytes()
    summary = json.loads((tmp_path / "many" / "seeds_summary.json").read_text())
    assert summary["seeds"] == [3, 1]
    for m, row in summary["experiments"]["replay"]["methods"].items():
        per_seed = [json.loads((tmp_path / "many" / f"seed{s}" / "table1.json").read_text())
                    ["summaries"]["replay"][m]["n_success"] for s in (3, 1)]
        assert row["successes"] == per_seed
    assert (tmp_path / "many" / "seeds_summary.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "Table I at 2 seeds (3, 1)" in r.output


def test_a_rerun_reads_the_seeds_an_earlier_run_finished_and_runs_the_rest(tmp_path, monkeypatch):
    def run(n_exec=1):
        texts = []
        S.run_seeds("360077", tmp_path, "toy1d", [0, 1], n_exec=n_exec, n_demos=2, rows="replay", workers=1,
                    progress=lambda done, total, text: texts.append(text))
        return texts

    assert run() == ["seed 0", "seed 1"]
    table = S.seed_folder(tmp_path, 1) / "table1.json"
    before, summary = table.stat().st_mtime_ns, (tmp_path / "seeds_summary.json").read_bytes()
    assert run() == ["seed 0 (from an earlier run)", "seed 1 (from an earlier run)"]
    assert table.stat().st_mtime_ns == before and (tmp_path / "seeds_summary.json").read_bytes() == summary
    # a seed whose stamp is missing (interrupted after its folder was published) runs again
    (tmp_path / ".seeds" / "seed0.json").unlink()
    assert run() == ["seed 1 (from an earlier run)", "seed 0"]
    # other settings: every seed runs again
    assert run(n_exec=2) == ["seed 0", "seed 1"]
    meta = json.loads(table.read_text())["meta"]
    assert meta["n_exec"] == 2
    # the table says which code and libraries made it (provenance for tables compared across labs)
    assert meta["code_version"]["libraries"]["mujoco"] == mujoco.__version__
    assert meta["code_version"]["libraries"]["numpy"] == np.__version__
    # other code (an edit that changes what the experiments compute): every seed runs again
    real = S.code_version(S.TABLE_MODULES)
    monkeypatch.setattr(S, "code_version", lambda names: {**real, "sources": "0" * 16})
    assert run(n_exec=2) == ["seed 0", "seed 1"]


@pytest.mark.parametrize("args, message", [
    (["--seeds", "2-1"], "--seeds '2-1' is invalid"),
    (["--seed", "1", "--seeds", "1,2"], "give --seed or --seeds, not both"),
    (["--workers", "2"], "give it with --seeds"),
    (["--seeds", "0,1", "--method", "x=missing_file.py:train"], "there is no file missing_file.py"),
])
def test_bad_seed_options_are_one_line(tmp_path, args, message):
    r = CliRunner().invoke(main, ["experiments", *QUICK, "--out", str(tmp_path / "o"), *args])
    assert r.exit_code == 1 and message in r.output and r.output.strip().count("\n") == 0
    assert not (tmp_path / "o" / "seeds_summary.md").exists()


def test_a_failing_seed_names_itself_and_no_summary_is_written(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("def train(demos):\n    raise KeyError('force_z')\n")
    r = CliRunner().invoke(main, ["experiments", *QUICK, "--seeds", "4", "--method", f"bad={bad}:train",
                                  "--out", str(tmp_path / "o")])
    assert r.exit_code == 1 and r.output.startswith("Error: seed 4: method 'bad' failed to train")
    assert "no summary written" in r.output and r.output.strip().count("\n") == 0
    assert not (tmp_path / "o" / "seeds_summary.md").exists()
    assert not any((tmp_path / "o" / "seed4").rglob("*"))  # the seed's staging folder is gone too


@pytest.mark.slow
def test_seeds_in_worker_processes_give_the_same_bytes(tmp_path):
    for w in ("1", "2"):
        r = CliRunner().invoke(main, ["experiments", *QUICK, "--seeds", "0-2", "--workers", w,
                                      "--out", str(tmp_path / w)])
        assert r.exit_code == 0, r.output
    for name in ("seeds_summary.json", "seeds_summary.md", "seeds_summary.png", "seed2/table1.json"):
        assert (tmp_path / "1" / name).read_bytes() == (tmp_path / "2" / name).read_bytes()


def test_error_ratios_leave_out_cases_without_executions():
    from poempel_sim.experiments.metrics import error_ratios
    cases = [{"CIC": 0.5, "DMP": 0.25, "FA-ProDMP": 0.05},      # 0.05 / 0.25 = 0.2, on the bar
             {"CIC": 0.1, "FA-ProDMP": float("nan")},           # every FA-ProDMP execution diverged
             {"FA-ProDMP": 0.1},                                # no baseline ran
             {"ProMP": 0.2, "ProDMP": float("nan"), "FA-ProDMP": 0.1}]  # 0.5 against ProMP
    r = error_ratios(cases, "variant")
    assert r["best_baseline"] == ["DMP", "ProMP"] and r["per_variant"] == pytest.approx([0.2, 0.5])
    assert r["variants_at_most_bar"] == 1 and r["median"] == pytest.approx(0.35)
    assert error_ratios([{"FA-ProDMP": 0.1}], "seed") is None


def test_an_interrupted_run_of_seeds_says_in_one_line_what_it_kept(tmp_path, monkeypatch):
    def interrupted(*args, **kw):
        args[-1](1, 3, "seed 0")  # progress
        raise KeyboardInterrupt

    monkeypatch.setattr(S, "run_seeds", interrupted)
    r = CliRunner().invoke(main, ["experiments", *QUICK, "--seeds", "0-2", "--quiet", "--out", str(tmp_path)])
    assert r.exit_code == 130
    assert r.output.strip() == (f"Error: interrupted: 1 of 3 seeds are done in {tmp_path}; run the same "
                                "command again to run the others")
