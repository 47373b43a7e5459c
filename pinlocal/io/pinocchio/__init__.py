"""Pinocchio models as mechanisms, screw models as Pinocchio models, and the Pinocchio cross-check.

* :mod:`~pinlocal.io.pinocchio.reader` -- :func:`from_pinocchio` (``pin.Model`` + loop closures ->
  :class:`~pinlocal.mechanism.Mechanism`); :mod:`~pinlocal.io.pinocchio.constraints` -- the
  closures and actuation models Pinocchio 4 hands out (:func:`constraint_list`, :func:`actuated_names`)
  and fixing a free-flyer base.
* :mod:`~pinlocal.io.pinocchio.robot` -- :class:`RobotModel` (``Mechanism.robot``: the ``pin.Model``,
  closures, joint map, re-based charts), :func:`world_screws` along the tree.
* :mod:`~pinlocal.io.pinocchio.export` -- :func:`build_pinocchio_model` (:class:`ChainModel`: one serial
  chain per loop of a screw model), :func:`pinocchio_model`.
* :mod:`~pinlocal.io.pinocchio.check` -- :func:`check`, the cross-check of the engine's screws and loop
  transforms against Pinocchio (:class:`CheckResult`).

Pinocchio's Jacobians and motions are linear first; pinlocal's screws are omega first
(:func:`pinlocal.screws.from_pinocchio` swaps the halves).
"""
from __future__ import annotations

from .check import CheckResult, check
from .constraints import actuated_names, constraint_list
from .export import ChainModel, build_pinocchio_model, pinocchio_model
from .reader import from_pinocchio
from .robot import Closure, JointMap, RobotModel, _pin, mimic_world_screws, path_transform, world_screws

__all__ = ["Closure", "JointMap", "RobotModel", "ChainModel", "from_pinocchio", "pinocchio_model",
           "build_pinocchio_model", "world_screws", "mimic_world_screws", "path_transform", "CheckResult", "check",
           "constraint_list", "actuated_names", "_pin"]
