"""Which source files a computation is made of, and one digest over them (the cache's version).

Two computations are versioned this way:

* **A user's method** (:mod:`.contenders`). A contender's sweep results are cached under a version.
  Hashing its own file alone misses an edit to a helper module that it imports, and then a rerun
  would silently serve results of the old code. The import statements of the module are read (not
  run) and followed through every module that is the user's own: a module whose file lies outside
  the interpreter's standard library and installed packages, and outside this package.
  Third-party libraries are versioned by their installers, and POEMPEL's own code is the same for
  every method (:func:`source_digest`).
* **POEMPEL's own code** (:func:`code_digest`), which the sweep's cache and the seeds' stamps are
  keyed by: the same imports are followed, this time through POEMPEL's packages only, and the
  digest is taken over each module's code with its docstrings left out, so that an edit of the
  documentation keeps the cache and an edit of the code that makes the numbers does not.

What cannot be seen without running the code, such as ``importlib.import_module(name)`` with a
computed name, is not followed.
"""
from __future__ import annotations

import ast
import functools
import hashlib
import importlib.metadata
import importlib.util
import sys
import sysconfig
from pathlib import Path

from poempel_sim.blas import kernel

#: Top-level packages of POEMPEL itself: never part of a user's method.
OWN_PACKAGES = ("poempel_cad", "poempel_sim", "faprodmp")
#: The installed libraries whose releases can change POEMPEL's numbers: the physics (mujoco), the
#: linear algebra (numpy), and the meshes the scenes are made of (manifold3d, trimesh, coacd).
RESULT_LIBRARIES = ("mujoco", "numpy", "manifold3d", "trimesh", "coacd")


def _installed_roots() -> tuple[Path, ...]:
    """Directories of the standard library and of installed packages, for this interpreter and its
    base (a virtual environment has both)."""
    roots = set()
    for scheme_vars in ({}, {"base": sys.base_prefix, "platbase": sys.base_exec_prefix}):
        paths = sysconfig.get_paths(vars=scheme_vars) if scheme_vars else sysconfig.get_paths()
        for key in ("stdlib", "platstdlib", "purelib", "platlib"):
            if paths.get(key):
                roots.add(Path(paths[key]).resolve())
    return tuple(sorted(roots))


def _is_users(name: str, origin: str | None, roots) -> bool:
    if not origin or not origin.endswith(".py") or name.split(".")[0] in OWN_PACKAGES:
        return False
    path = Path(origin).resolve()
    return path.is_file() and not any(path.is_relative_to(r) for r in roots)


def _find(name: str):
    """The spec of module ``name`` or None. Looking up ``a.b`` imports package ``a``; that is only
    asked for once ``a`` is known to be the user's own."""
    try:
        return importlib.util.find_spec(name)
    except (ImportError, ValueError, AttributeError):  # not there, or a module without a spec
        return None


def _imported_names(tree: ast.AST, package: str | None) -> list[str]:
    """Absolute names of the modules (and of the names that may be submodules) a source imports."""
    names = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                if not package:
                    continue  # a relative import outside a package fails when it runs
                try:
                    base = importlib.util.resolve_name("." * node.level + (node.module or ""), package)
                except ImportError:
                    continue
            else:
                base = node.module
            names.append(base)
            names += [f"{base}.{a.name}" for a in node.names if a.name != "*"]
    return names


def _follow_imports(start: Path, package: str | None, follows) -> list[Path]:
    """``start`` and the source files of every module it imports, directly or through a module
    already followed, for which ``follows(name, origin)`` holds; sorted."""
    seen = {start: package}
    todo = [start]
    while todo:
        path = todo.pop()
        try:
            tree = ast.parse(path.read_bytes(), filename=str(path))
        except (SyntaxError, ValueError):
            continue  # the import itself reports it
        for name in _imported_names(tree, seen[path]):
            parts = name.split(".")
            # the top-level package first: a third-party package is not imported to look inside it
            for k in range(1, len(parts) + 1):
                spec = _find(".".join(parts[:k]))
                if spec is None or not follows(spec.name, spec.origin):
                    break
                found = Path(spec.origin).resolve()
                if found not in seen:
                    seen[found] = spec.name if spec.submodule_search_locations is not None else spec.parent
                    todo.append(found)
    return sorted(seen)


def local_sources(module) -> list[Path]:
    """The source files of ``module`` and of every user's module that it imports, directly or
    through another user's module, sorted; empty when ``module`` has no source file."""
    origin = getattr(module, "__file__", None)
    if not origin or not Path(origin).is_file():
        return []
    roots = _installed_roots()
    return _follow_imports(Path(origin).resolve(), getattr(module, "__package__", None) or None,
                           lambda name, found: _is_users(name, found, roots))


def source_digest(module) -> str:
    """First 12 hex digits of a SHA-256 over the method's sources ("" when it has none).

    With no user's module imported this is the digest of the module's own file, as before such
    modules were followed, so existing cache entries keep their names.
    """
    files = local_sources(module)
    if not files:
        return ""
    main = Path(module.__file__).resolve()
    h = hashlib.sha256(main.read_bytes())
    others = [f for f in files if f != main]
    if others:
        for f in others:  # sorted: the same files give the same digest wherever the folder is
            h.update(b"\0" + f.name.encode() + b"\0" + hashlib.sha256(f.read_bytes()).digest())
    return h.hexdigest()[:12]


def own_sources(names, packages=OWN_PACKAGES) -> list[Path]:
    """The source files of the modules ``names`` (dotted, importable) and of every module of
    ``packages`` that they import, directly or through each other, sorted.

    ValueError when a name is not a module with a source file."""
    def follows(name: str, origin: str | None) -> bool:
        return name.split(".")[0] in packages and bool(origin) and origin.endswith(".py")

    files = set()
    for name in names:
        spec = _find(name)
        if spec is None or not spec.origin or not spec.origin.endswith(".py"):
            raise ValueError(f"{name!r} is not a Python module with a source file")
        package = spec.name if spec.submodule_search_locations is not None else spec.parent
        files.update(_follow_imports(Path(spec.origin).resolve(), package or None, follows))
    return sorted(files)


class _NoDocstrings(ast.NodeTransformer):
    """Drops every statement that is a bare string: docstrings of modules, classes and functions,
    and the strings that document an attribute after its assignment. None of them runs."""

    def visit_Expr(self, node):
        if isinstance(node.value, ast.Constant) and isinstance(node.value.value, str):
            return None
        return node


def code_text(path) -> str:
    """The code of a Python source file without its comments, docstrings and layout: the dump of
    its syntax tree with the bare strings removed (the same for two files that run the same, under
    one Python release: the form of the dump may change between releases, and so the digest)."""
    tree = ast.parse(Path(path).read_bytes(), filename=str(path))
    return ast.dump(_NoDocstrings().visit(tree), annotate_fields=False)


def code_digest(names, packages=OWN_PACKAGES) -> str:
    """First 16 hex digits of a SHA-256 over the code (:func:`code_text`) of the modules ``names``
    and of every module of ``packages`` that they import (:func:`own_sources`).

    Each file enters with its path relative to its top-level package, so a clone in another folder
    gives the same digest."""
    h = hashlib.sha256()
    for path in own_sources(names, packages):
        h.update(_package_path(path, packages).encode() + b"\0" + code_text(path).encode() + b"\0")
    return h.hexdigest()[:16]


def _package_path(path: Path, packages) -> str:
    """``path`` from its top-level package on (``poempel_sim/scene.py``)."""
    parts = path.parts
    for i in range(len(parts) - 1, -1, -1):
        if parts[i] in packages:
            return "/".join(parts[i:])
    return path.name


def library_versions(names=RESULT_LIBRARIES) -> dict:
    """The installed release of each library in ``names`` ("not installed" for a missing one)."""
    out = {}
    for name in names:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


@functools.lru_cache(maxsize=None)
def fn_identity(fn) -> str:
    """A function's name, with the arguments of any ``functools.partial`` around it: what a cache key
    needs to tell two episode or target functions apart across processes (``id`` would not)."""
    if isinstance(fn, functools.partial):
        kw = ",".join(f"{k}={fn.keywords[k]!r}" for k in sorted(fn.keywords))
        return f"partial({fn_identity(fn.func)},{fn.args!r},{kw})"
    return f"{getattr(fn, '__module__', '?')}.{getattr(fn, '__qualname__', repr(fn))}"


def code_version(names: tuple) -> dict:
    """What the numbers computed by the modules ``names`` depend on besides their inputs: the
    digest of POEMPEL's code that they reach (:func:`code_digest`), the releases of
    :data:`RESULT_LIBRARIES`, and the BLAS kernels NumPy runs on (:func:`poempel_sim.blas.kernel`:
    two kernel sets can round a contact at a groove edge either way). Read once per process (the
    files do not change while it runs)."""
    return {"sources": code_digest(names), "libraries": library_versions(), "blas": kernel()}
