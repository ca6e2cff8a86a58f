"""Which episode function runs the experiments: the MuJoCo scene or the quick 1-D model.

``resolve("auto")`` takes :func:`scene_episode` (``poempel_sim.episode.run_episode`` on the full
scene, with the experiments' controller and sensor settings) when that module exists, otherwise
:func:`.toy1d.run_episode`. Both are module-level functions, so they pickle into worker processes
and onto Dask workers.

Settings of the scene episodes (the same for demonstrations and every method)
-------------------------------------------------------------------------------
* Translational impedance :data:`SCENE_K_TRANS_N_PER_M` = 4000 N/m (rotation 60 N·m/rad). With the
  controller's default 1500 N/m, breaking a groove's detent needs 10–13 mm of spring wind-up, and
  once it breaks the wound-up spring throws the plug through every later groove to the bottom in
  ~0.3 s (REFERENCE §10), so no operator can stop in a groove that is not the last. At 4000 N/m the
  clicks of a 2.5 mm-pitch layout are 0.2–0.6 s apart at 8 mm/s, and the firm plug still needs about
  three times the soft plug's wind-up (4 mm against 1.3 mm). A real Panda runs 3000–4000 N/m.
* Measured wrench: white noise of :data:`SCENE_FORCE_NOISE_N` per force channel (and 0.02 N·m per
  torque channel) before the sensor's 30 Hz low-pass, drawn from the episode's seed -- without it
  every execution of a deterministic policy would be identical.
"""
from __future__ import annotations

import functools
import importlib
from dataclasses import dataclass
from typing import Callable

import numpy as np

from . import toy1d
from .geometry import assembly_socket_target, toy_socket_target

MODELS = ("auto", "mujoco", "toy1d")
#: Translational Cartesian impedance of every scene episode, N/m (see the module docstring).
SCENE_K_TRANS_N_PER_M = 4000.0
#: Std of the white noise on each measured force channel, N (before the 30 Hz low-pass).
SCENE_FORCE_NOISE_N = 0.5
#: Controller of the scene episodes ("cartesian": the Python Cartesian impedance; "fast": in MuJoCo).
SCENE_CONTROLLER = "cartesian"


def scene_settings(controller: str = SCENE_CONTROLLER) -> dict:
    """Keyword arguments of ``poempel_sim.episode.run_episode`` for the experiments."""
    from poempel_sim.control import CartesianImpedanceConfig
    from poempel_sim.sensing import SensorModelConfig
    return {"controller": controller,
            "controller_config": CartesianImpedanceConfig(k_trans_n_per_m=SCENE_K_TRANS_N_PER_M),
            "sensor_config": SensorModelConfig(noise_std=(SCENE_FORCE_NOISE_N,) * 3 + (0.02,) * 3)}


@functools.lru_cache(maxsize=64)
def _pre_insertion_pos_m(config: str) -> np.ndarray:
    """The pre-insertion position of ``config``'s plug frame, m (geometry, once per configuration)."""
    from poempel_sim.scene import scene_info
    pos = scene_info(config).pre_insertion_pos_m.copy()
    pos.flags.writeable = False
    return pos


def scene_episode(config, policy, seed, *, duration_s=None, controller: str = SCENE_CONTROLLER,
                  start_from: str | None = None, **kw):
    """One episode on the MuJoCo scene with the experiments' settings (picklable).

    ``start_from`` (a configuration string) starts the episode at that configuration's pre-insertion
    pose instead of this one's, so that the setups of one experiment share a start pose."""
    from poempel_sim.episode import run_episode
    if start_from is not None:
        kw["start_pos_m"] = _pre_insertion_pos_m(start_from)
    return run_episode(config, policy, seed, duration_s=duration_s, **(scene_settings(controller) | kw))


def scene_resense(result, seed: int):
    """``result`` (run by :func:`scene_episode` with ``keep_true_wrench=True``) measured with the
    noise of ``seed`` (:func:`poempel_sim.episode.resense`; the sensor settings do not depend on
    the controller)."""
    from poempel_sim.episode import resense
    return resense(result, seed, scene_settings()["sensor_config"])


#: Lets :class:`.openloop.OpenLoopMemo` reuse the physics of open-loop executions.
scene_episode.resense = scene_resense
#: ... and go on from where a demonstration stopped (``run_episode``'s ``resume_from``), which
#: ``run_episode`` can only with the Python Cartesian controller (:func:`.openloop.resumes`).
scene_episode.resumes = lambda bound: bound.get("controller", SCENE_CONTROLLER) == "cartesian"


@dataclass(frozen=True)
class Backend:
    name: str
    run_fn: Callable
    target_fn: Callable


def resolve(name: str = "auto", controller: str = SCENE_CONTROLLER) -> Backend:
    """The backend called ``name`` (one of ``MODELS``); ``controller`` selects the scene's controller."""
    if name not in MODELS:
        raise ValueError(f"unknown model {name!r}; choose one of {', '.join(MODELS)}")
    if name in ("auto", "mujoco"):
        try:
            importlib.import_module("poempel_sim.episode")  # is the MuJoCo runner importable here?
        except ImportError:
            if name == "mujoco":
                raise ValueError("the MuJoCo episode runner (poempel_sim.episode) is not available yet; "
                                 "use --model toy1d") from None
        else:
            run = scene_episode if controller == SCENE_CONTROLLER else functools.partial(scene_episode,
                                                                                         controller=controller)
            return Backend("mujoco", run, functools.partial(assembly_socket_target, point="plug"))
    return Backend("toy1d", toy1d.run_episode, toy_socket_target)
