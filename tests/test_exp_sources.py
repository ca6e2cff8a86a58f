"""A user's method is versioned by its own sources: its file and the user's modules it imports."""
import hashlib
import shutil
import sys
import textwrap
import zlib
from pathlib import Path

import pytest

from poempel_sim.experiments import sources
from poempel_sim.experiments.contenders import load

EXAMPLE = Path(__file__).resolve().parents[1] / "docs" / "examples" / "mean_replay.py"


@pytest.fixture
def isolated_imports(monkeypatch):
    """Each test imports its own files; what they add to the import path and the module table goes."""
    monkeypatch.setattr(sys, "path", list(sys.path))
    before = set(sys.modules)
    yield
    for name in set(sys.modules) - before:
        del sys.modules[name]


def _write(root: Path, files: dict) -> None:
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text))


def _uniq(tmp_path: Path, stem: str) -> str:
    """A module name no other test uses, since sys.modules is shared by the whole run."""
    return f"{stem}_{zlib.crc32(str(tmp_path).encode()):08x}"


def test_a_method_without_imports_of_its_own_keeps_the_digest_of_its_file(isolated_imports):
    c = load(f"mean={EXAMPLE}:train")  # imports numpy only
    assert c.version == hashlib.sha256(EXAMPLE.read_bytes()).hexdigest()[:12]


def test_a_file_finds_its_helper_beside_it_and_the_helper_is_part_of_the_version(tmp_path, isolated_imports):
    helper = _uniq(tmp_path, "helper")
    _write(tmp_path, {
        "mine.py": f"""
            import json, numpy
            from poempel_sim.experiments import toy1d
            from {helper} import HOLD_S

            def train(demos):
                return lambda rng: None
        """,
        f"{helper}.py": "HOLD_S = 0.5\n",
    })
    c = load(f"mine={tmp_path / 'mine.py'}:train")
    files = sources.local_sources(sys.modules[c.train.__module__])
    # the standard library, numpy and POEMPEL are not the user's
    assert [f.name for f in files] == [f"{helper}.py", "mine.py"]
    assert load(f"mine={tmp_path / 'mine.py'}:train").version == c.version
    (tmp_path / f"{helper}.py").write_text("HOLD_S = 0.6\n")
    assert load(f"mine={tmp_path / 'mine.py'}:train").version != c.version


def test_a_package_is_followed_through_relative_submodule_and_lazy_imports(tmp_path, isolated_imports, monkeypatch):
    lab = _uniq(tmp_path, "lab")
    _write(tmp_path, {
        f"{lab}/__init__.py": "",
        f"{lab}/controllers.py": f"""
            from .shapes import ramp
            from {lab} import gains

            def train(demos):
                import {lab}.deep.later  # imported when it runs, seen all the same
                return lambda rng: None
        """,
        f"{lab}/shapes.py": "from . import controllers\nramp = 1\n",  # a cycle ends
        f"{lab}/gains.py": "K = 1\n",
        f"{lab}/deep/__init__.py": "",
        f"{lab}/deep/later.py": "import os\n",
        f"{lab}/unused.py": "X = 1\n",
    })
    monkeypatch.chdir(tmp_path)
    c = load(f"mine={lab}.controllers:train")
    files = sources.local_sources(sys.modules[f"{lab}.controllers"])
    rel = sorted(str(f.relative_to(tmp_path)) for f in files)
    assert rel == sorted(f"{lab}/{p}" for p in ("__init__.py", "controllers.py", "shapes.py", "gains.py",
                                                "deep/__init__.py", "deep/later.py"))
    (tmp_path / lab / "deep" / "later.py").write_text("import os, sys\n")
    assert sources.source_digest(sys.modules[f"{lab}.controllers"]) != c.version
    (tmp_path / lab / "unused.py").write_text("X = 2\n")  # not imported: not part of it
    (tmp_path / lab / "deep" / "later.py").write_text("import os\n")
    assert sources.source_digest(sys.modules[f"{lab}.controllers"]) == c.version


def test_the_same_sources_in_another_folder_give_the_same_version(tmp_path, isolated_imports):
    helper = _uniq(tmp_path, "helper")
    _write(tmp_path / "a", {"mine.py": f"import {helper}\ntrain = print\n", f"{helper}.py": "X = 1\n"})
    shutil.copytree(tmp_path / "a", tmp_path / "b")
    first = load(f"mine={tmp_path / 'a' / 'mine.py'}:train").version
    del sys.modules[helper]
    sys.path.remove(str(tmp_path / "a"))
    assert load(f"mine={tmp_path / 'b' / 'mine.py'}:train").version == first


# --- POEMPEL's own code: the version of the sweep's cache and of the seeds' stamps -----------------

def test_code_text_ignores_docstrings_comments_and_layout_but_not_code(tmp_path):
    a, b, c = tmp_path / "a.py", tmp_path / "b.py", tmp_path / "c.py"
    a.write_text('"""Module."""\nK = 2  # N/m\n"""The stiffness."""\n\ndef f(x):\n    """Doc."""\n    return K * x\n')
    b.write_text('K = 2\ndef f(x):\n    # a comment only\n    return K*x\n')
    c.write_text('K = 3\ndef f(x):\n    return K*x\n')
    assert sources.code_text(a) == sources.code_text(b)
    assert sources.code_text(a) != sources.code_text(c)


def test_code_digest_follows_the_packages_imports_only(tmp_path, isolated_imports, monkeypatch):
    pkg = _uniq(tmp_path, "ownpkg")
    files = {
        f"{pkg}/__init__.py": "",
        f"{pkg}/run.py": "import numpy\nfrom . import physics\n\ndef run():\n    return physics.G\n",
        f"{pkg}/physics.py": '"""Gravity."""\nG = 9.81  # m/s²\n',
        f"{pkg}/plots.py": "from .run import run\nCOLOUR = 'k'\n",
    }
    _write(tmp_path / "one", files)
    _write(tmp_path / "two", files)
    monkeypatch.syspath_prepend(str(tmp_path / "one"))
    names, packages = (f"{pkg}.run",), (pkg,)
    assert [f.name for f in sources.own_sources(names, packages)] == ["__init__.py", "physics.py", "run.py"]
    first = sources.code_digest(names, packages)

    physics = tmp_path / "one" / pkg / "physics.py"
    physics.write_text('"""Gravity, standard (ISO 80000-3)."""\nG = 9.81\n')
    (tmp_path / "one" / pkg / "plots.py").write_text("from .run import run\nCOLOUR = 'r'\n")
    assert sources.code_digest(names, packages) == first  # documentation and plots only
    physics.write_text("G = 9.80665\n")
    assert sources.code_digest(names, packages) != first

    # the same code in another folder gives the same digest
    physics.write_text('"""Gravity."""\nG = 9.81  # m/s²\n')
    for name in [m for m in sys.modules if m.split(".")[0] == pkg]:
        del sys.modules[name]
    monkeypatch.setattr(sys, "path", [str(tmp_path / "two")] + [p for p in sys.path if p != str(tmp_path / "one")])
    assert sources.own_sources(names, packages)[0].is_relative_to(tmp_path / "two")
    assert sources.code_digest(names, packages) == first


def test_the_sweeps_code_is_the_methods_scene_and_parts_not_its_tables_and_figures():
    from poempel_sim.experiments import sweep
    files = {"/".join(f.parts[-2:]) for f in sources.own_sources(sweep.RESULT_MODULES)}
    for needed in ("faprodmp/replan.py", "faprodmp/prodmp.py", "experiments/hyper.py", "experiments/operator.py",
                   "experiments/methods.py", "poempel_sim/snapfit_physics.py", "poempel_sim/control.py",
                   "poempel_cad/socket.py", "poempel_cad/stiffness.py"):
        assert needed in files
    assert not files & {"experiments/figures.py", "experiments/cli.py", "experiments/sweep.py", "faprodmp/plots.py"}
    with pytest.raises(ValueError, match="is not a Python module"):
        sources.own_sources(("poempel_sim.no_such_module",))
