"""Names of a package loaded on first use, so that importing the package stays light."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from importlib import import_module
from typing import Any


def lazy_exports(
    namespace: dict[str, Any],
    names: Mapping[str, str],
    aliases: Mapping[str, tuple[str, str]] | None = None,
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """A package's ``__getattr__`` and ``__dir__`` (PEP 562) for names defined elsewhere.

    Parameters
    ----------
    namespace : dict
        The package's ``globals()``; a name, once loaded, is kept there, so later look-ups
        do not come back here.
    names : mapping
        Name -> the module that defines it under that name.
    aliases : mapping, optional
        Name -> (module, the name it has there), for names kept under an old spelling.
    """
    aliases = dict(aliases or {})
    package = namespace["__name__"]

    def __getattr__(name: str) -> Any:
        if name in names:
            home, attribute = names[name], name
        elif name in aliases:
            home, attribute = aliases[name]
        else:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(import_module(home), attribute)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted({*namespace, *names, *aliases})

    return __getattr__, __dir__
