"""tslp: grasp exploration with learned priors."""

from importlib.metadata import PackageNotFoundError, version

from tslp_core.hookspecs import hookimpl

try:
    __version__ = version("tslp")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

__all__ = ["__version__", "hookimpl"]
