"""The one error hierarchy of ssk.

Every error message says what is wrong *and* what to do about it; the CLI prints it as a
single ``ssk: error: ...`` line and exits with status 2.
"""


class SskError(Exception):
    """Base of every error ssk raises on purpose (bad input, impossible request)."""

    exit_code = 2


class InputError(SskError):
    """An input file is missing, unreadable or malformed (SVG, JSON, mesh, cloud)."""


class ArtifactError(InputError):
    """An HDF5 artifact is of the wrong kind or version, or its datasets are invalid."""


class UsageError(SskError):
    """An option value is out of range or options contradict each other."""


class EmptyInputError(InputError):
    """The input holds nothing to work on (an SVG with no drawable element, an empty cloud)."""


class GeometryError(SskError):
    """The geometry does not allow the request (not a disk, drawing does not fit, flipped map)."""


class ReachError(SskError):
    """The robot cannot reach what the plan needs."""


class SimulationError(SskError):
    """The physics simulation could not carry out the plan."""


class LocalizationError(SskError):
    """A scan cannot fix the base's pose: it misses the wall or matches many poses equally."""


class SskWarning(UserWarning):
    """Something the user should know that does not stop the stage (skipped <text>, dropped
    components). Issue with ``warnings.warn(msg, SskWarning)``; the CLI prints
    ``ssk: warning: msg`` on stderr."""


# ----------------------------------------------------------------------------------------
# naming options: the core names a parameter as `name` (its Python keyword); the CLI shows
# the flag the user typed (``--name``), the Python API the keyword itself
import re as _re

_PARAMETER = _re.compile(r"`([a-z][a-z0-9_]*)`")


def name_options(message: str, flags: dict[str, str] | None = None) -> str:
    """``message`` with each `parameter` written as its command-line flag from ``flags``
    (keyword → flag, e.g. {"max_spacing": "--max-spacing"}); a parameter the mapping lacks is
    written as the bare keyword (what a Python caller passes)."""
    flags = flags or {}
    return _PARAMETER.sub(lambda m: flags.get(m.group(1), m.group(1)), str(message))
