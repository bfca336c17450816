"""Controllers: the protocol every tracking law follows, and the registry of controller types.

A controller is built once per run from a :class:`ControllerContext` and then stepped (the
:class:`Controller` protocol, :mod:`workbench.controllers.base`). Which controllers exist, with
their typed options and the files they read, is :mod:`workbench.controllers.registry`: the
built-ins, the ``workbench.controllers`` entry points of installed packages, and
``package.module:factory`` names. Unknown names fail with the list of valid ones.
"""

from __future__ import annotations

from workbench.controllers.base import Controller, ControllerContext, Factory
from workbench.controllers.registry import (CONTROLLERS, GROUP, ControllerType, FileOption, PluginController, available,
                                            build, factory, get, problem)

__all__ = ["CONTROLLERS", "GROUP", "Controller", "ControllerContext", "ControllerType", "Factory", "FileOption",
           "PluginController", "available", "build", "factory", "get", "problem"]
