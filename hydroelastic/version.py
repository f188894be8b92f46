"""The installed version of the package (``hydroelastic.__version__``)."""
from importlib import metadata as _metadata

try:
    __version__ = _metadata.version("hydroelastic")
except _metadata.PackageNotFoundError:     # a source tree that is not installed
    __version__ = "0+unknown"
