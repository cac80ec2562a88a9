"""Artifacts (the package; split by responsibility in the next commit)."""

from . import kinds as _kinds

globals().update({k: v for k, v in vars(_kinds).items() if not k.startswith("__")})
