"""Names of a package loaded on first use, so that importing the package stays light."""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping
from importlib import import_module
from typing import Any


def lazy_exports(
    namespace: dict[str, Any],
    names: Mapping[str, str],
    deprecated: Mapping[str, tuple[str, str]] | None = None,
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """A package's ``__getattr__`` and ``__dir__`` (PEP 562) for names loaded on first use.

    Parameters
    ----------
    namespace : dict
        The package's ``globals()``; a name, once loaded, is kept there, so later look-ups
        do not come back here.
    names : mapping
        Name -> the module of this package that defines it under that name.
    deprecated : mapping, optional
        Name -> (module, the name it has there), for old import paths that still work: each
        look-up warns (:class:`DeprecationWarning`) and names the path to use. They are not
        kept in ``namespace``, so every use warns, and ``__dir__`` does not list them.
    """
    deprecated = dict(deprecated or {})
    package = namespace["__name__"]

    def __getattr__(name: str) -> Any:
        if name in names:
            value = getattr(import_module(names[name]), name)
            namespace[name] = value
            return value
        if name in deprecated:
            home, attribute = deprecated[name]
            warnings.warn(
                f"{package}.{name} is {home}.{attribute}: import it from there (this path "
                "goes in the next minor version)",
                DeprecationWarning,
                stacklevel=2,
            )
            return getattr(import_module(home), attribute)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        return sorted({*namespace, *names})

    return __getattr__, __dir__
