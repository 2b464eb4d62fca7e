"""No public function of the package takes more than :data:`LIMIT` parameters.

A function with many settings takes an options object (an
:class:`~activetissue.options.Options` subclass: each setting declared once, with its
default, unit, help and check) and keeps keywords only as a convenience that builds one
(``run_compression(droplet, out, options=None, *, parameters=None, dt=..., seed=...,
progress=None, quiet=False, **fields)``). The scan imports every module of the package
(the numba kernels excepted) and counts the parameters of every public function and method
defined there: ``*args`` and ``**kwargs`` themselves and ``self``/``cls`` are not counted.
The ``__init__`` a dataclass generates is a record's fields, not a function's settings, and
is not counted either.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import warnings
from collections.abc import Callable, Iterator

import activetissue

LIMIT = 12
"""Parameters a public function may take, ``*args``, ``**kwargs`` and ``self`` not counted."""

SKIPPED_MODULES = {
    "activetissue.model.kernels": "numba kernels: flat arrays and scalars, no objects",
}
"""Modules not scanned, with the reason (and every ``__main__``: it runs the command line)."""

ALLOWED: dict[str, str] = {}
"""Functions still over the limit, each with the reason. Remove an entry once it is fixed."""


def _modules() -> Iterator[str]:
    for info in pkgutil.walk_packages(activetissue.__path__, "activetissue."):
        if info.name not in SKIPPED_MODULES and not info.name.endswith(".__main__"):
            yield info.name


def _generated(func: Callable) -> bool:
    """A method that ``dataclasses`` (or another code generator) wrote: no source file."""
    return func.__code__.co_filename.startswith("<")


def _functions(module_name: str) -> Iterator[tuple[str, Callable]]:
    """The public functions and methods defined in the module (not those it imports)."""
    with warnings.catch_warnings():  # an old path's shim says where its names moved
        warnings.simplefilter("ignore", DeprecationWarning)
        module = importlib.import_module(module_name)
    for name, obj in vars(module).items():
        if name.startswith("_") or getattr(obj, "__module__", None) != module_name:
            continue
        if inspect.isfunction(obj):
            yield f"{module_name}.{name}", obj
        elif inspect.isclass(obj):
            for attr, member in vars(obj).items():
                if attr.startswith("_") and attr != "__init__":
                    continue
                if isinstance(member, staticmethod | classmethod):
                    member = member.__func__
                if inspect.isfunction(member) and not _generated(member):
                    yield f"{module_name}.{name}.{attr}", member


def parameter_count(func: Callable) -> int:
    """Parameters of ``func``, less ``*args``, ``**kwargs``, ``self`` and ``cls``."""
    skip = (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD)
    return sum(
        1
        for p in inspect.signature(func).parameters.values()
        if p.kind not in skip and p.name not in ("self", "cls")
    )


def over_the_limit() -> dict[str, int]:
    """Every public function or method of the package with more than :data:`LIMIT`."""
    found = {}
    for module_name in _modules():
        for qualname, func in _functions(module_name):
            n = parameter_count(func)
            if n > LIMIT:
                found[qualname] = n
    return found


def test_no_public_function_takes_more_than_the_limit():
    found = over_the_limit()
    new = {name: n for name, n in found.items() if name not in ALLOWED}
    listing = "\n".join(f"  {n:3d} {name}" for name, n in sorted(new.items(), key=lambda x: -x[1]))
    assert not new, (
        f"public functions with more than {LIMIT} parameters (take an Options object, keep "
        f"keywords as **fields):\n{listing}"
    )


def test_every_allowed_exception_is_still_needed():
    found = over_the_limit()
    fixed = sorted(name for name in ALLOWED if name not in found)
    assert not fixed, f"no longer over the limit, remove from ALLOWED: {fixed}"


def test_the_count_leaves_out_star_arguments_and_self():
    class Example:
        def method(self, a, b=1, *args, c, **kwargs):
            return None

    assert parameter_count(Example.method) == 3
    assert parameter_count(lambda *a, **k: None) == 0
