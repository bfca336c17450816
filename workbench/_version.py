"""The workbench's version, defined once: ``version`` in ``pyproject.toml``, read from the
installed distribution's metadata (:mod:`importlib.metadata`). Modules inside the package import
it from here, never from the top package ``workbench`` (whose ``__init__`` re-exports the public
API and would close an import circle).

A source tree that was never installed (no ``wmr-workbench`` metadata) reports ``0+unknown``
rather than a number it cannot know."""

from importlib.metadata import PackageNotFoundError, version

#: The distribution name in ``pyproject.toml``.
DISTRIBUTION = "wmr-workbench"

try:
    __version__ = version(DISTRIBUTION)
except PackageNotFoundError:  # a bare source tree: say so instead of inventing a version
    __version__ = "0+unknown"
