"""Lazy public exports of the sub-packages, and the deprecated module paths of 0.1.

Two mechanisms, both small:

- :func:`lazy_exports` gives a package a module ``__getattr__`` that imports a public
  name from the module that defines it on first use, so that ``import dmp_lwppr`` does
  not load MuJoCo, rerun or numba until they are needed. A name the package does not
  export, but that its 0.1 flat module defined (``dmp_lwppr.sim.load_humanoid``), is
  still found in the module it moved to, with a :class:`DeprecationWarning`.
- :class:`MovedModules` is a meta-path finder: importing a 0.1 module path that no
  longer exists (``dmp_lwppr.regressor``) warns and returns the module it became
  (``dmp_lwppr.lwppr.regressor``), the same object, so ``isinstance`` checks and module
  state are shared.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
import types
import warnings
from collections.abc import Callable, Mapping, Sequence
from typing import Any

#: 0.1 module path -> the module it became.
MOVED_MODULES: dict[str, str] = {
    "dmp_lwppr._lwppr_kernels": "dmp_lwppr.lwppr._kernels",
    "dmp_lwppr.regressor": "dmp_lwppr.lwppr.regressor",
    "dmp_lwppr.canonical": "dmp_lwppr.primitive.canonical",
    "dmp_lwppr._primitive_kernels": "dmp_lwppr.primitive._kernels",
    "dmp_lwppr.trajectory": "dmp_lwppr.primitive.trajectory",
    "dmp_lwppr.derivatives": "dmp_lwppr.primitive.derivatives",
    "dmp_lwppr._h5": "dmp_lwppr.recording._h5",
    "dmp_lwppr._files": "dmp_lwppr.recording._files",
    "dmp_lwppr.rigid_body_id": "dmp_lwppr.sim.identification",
    "dmp_lwppr.filmstrip": "dmp_lwppr.sim.filmstrip",
    "dmp_lwppr.court": "dmp_lwppr.tennis.court",
    "dmp_lwppr.ball": "dmp_lwppr.tennis.ball",
    "dmp_lwppr.machine": "dmp_lwppr.tennis.machine",
    "dmp_lwppr.affine": "dmp_lwppr.tennis.affine",
    "dmp_lwppr.aim": "dmp_lwppr.tennis.aim",
    "dmp_lwppr.restitution": "dmp_lwppr.tennis.restitution",
    "dmp_lwppr.rally": "dmp_lwppr.tennis.rally",
    "dmp_lwppr.teacher": "dmp_lwppr.tennis.teacher",
    "dmp_lwppr.showcase": "dmp_lwppr.tennis.showcase",
    "dmp_lwppr.inverse_dynamics": "dmp_lwppr.experiments.inverse_dynamics",
    "dmp_lwppr.inverse_kinematics": "dmp_lwppr.experiments.inverse_kinematics",
    "dmp_lwppr.synthetic": "dmp_lwppr.experiments.synthetic",
}


def _moved(old: str, new: str) -> None:
    warnings.warn(f"{old} is deprecated: it moved to {new}", DeprecationWarning, stacklevel=3)


def lazy_exports(
    package: str, exports: Mapping[str, str], legacy: Sequence[str] = ()
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """Module ``__getattr__`` and ``__dir__`` for a package with lazy public names.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    exports : mapping of str to str
        Public name -> the module (absolute, or relative to ``package``) that defines it.
    legacy : sequence of str
        Modules searched, with a :class:`DeprecationWarning`, for a name that is not
        exported (the 0.1 flat module of the same name moved there).

    Returns
    -------
    getattr, dir : callables
        To assign to the package's ``__getattr__`` and ``__dir__``.
    """
    namespace = sys.modules[package].__dict__

    def __getattr__(name: str) -> Any:
        source = exports.get(name)
        if source is not None:
            value = getattr(importlib.import_module(source, package), name)
            namespace[name] = value
            return value
        full = f"{package}.{name}"
        if name.startswith("_") or full in sys.modules or importlib.util.find_spec(full):
            # a private name, or a submodule not imported yet: the import system handles it
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        for module_name in legacy:
            module = importlib.import_module(module_name, package)
            if hasattr(module, name):
                _moved(f"{package}.{name}", f"{module.__name__}.{name}")
                return getattr(module, name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        return sorted(set(exports) | {k for k in namespace if not k.startswith("_")})

    return __getattr__, __dir__


class _AliasLoader(importlib.abc.Loader):
    def __init__(self, target: str) -> None:
        self.target = target

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> types.ModuleType:
        return types.ModuleType(spec.name)

    def exec_module(self, module: types.ModuleType) -> None:
        _moved(module.__name__, self.target)
        # the import system returns what sys.modules holds under the name after exec
        sys.modules[module.__name__] = importlib.import_module(self.target)


class MovedModules(importlib.abc.MetaPathFinder):
    """Meta-path finder that serves the 0.1 module paths of :data:`MOVED_MODULES`."""

    def find_spec(
        self, fullname: str, path: Any = None, target: Any = None
    ) -> importlib.machinery.ModuleSpec | None:
        new = MOVED_MODULES.get(fullname)
        if new is None:
            return None
        return importlib.machinery.ModuleSpec(fullname, _AliasLoader(new))


def install() -> None:
    """Add :class:`MovedModules` to ``sys.meta_path`` once."""
    if not any(isinstance(f, MovedModules) for f in sys.meta_path):
        sys.meta_path.append(MovedModules())
