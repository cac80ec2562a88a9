"""Artifact dataclasses and their HDF5 I/O — the only package that reads or writes artifacts.

Every artifact is one HDF5 file whose root carries ``ssk_schema = "ssk.<kind>/<major>"``,
``ssk_version`` and ``provenance`` (JSON: command line, inputs' names and SHA-256,
parameters, seed). Nested artifacts (the ``surface/`` group of poses, the ``poses/`` and
``reach/`` groups of a plan) are stored as groups carrying their own ``ssk_schema``.

Fields are declared with :func:`dataset` (an array with a symbolic shape and a dtype
class) or :func:`attribute` (a scalar root attribute). Symbolic dimensions ("K", "N", ...)
must agree across the datasets of one artifact; ``validate()`` checks shapes, dtypes and
finiteness, and runs the kind's own invariants.

Readers are versioned: :data:`READERS` maps ``(kind, major)`` to the class that reads that
layout; an older major with a registered upgrade is read and upgraded, an unknown one is
refused with a message that says which versions this ssk reads.

The modules, by responsibility: :mod:`.schema` (how fields are declared: :class:`Values`,
:func:`dataset`, :func:`attribute`, :func:`group`; the :class:`Artifact` base and its generic
checks), :mod:`.kinds` (the eight kinds and :data:`KINDS`/:data:`READERS`), :mod:`.provenance`
(provenance and the content digest), :mod:`.hdf5` (the writer and the budgeted reader),
:mod:`.store` (files and stdin). Every name is re-exported here: ``from ssk_cli.artifacts import
Plan``, ``artifacts.to_bytes``.
"""

from __future__ import annotations

import os  # noqa: F401  (tests patch artifacts.os.replace, as before the split)

from .. import tolerances  # noqa: F401  (artifacts.tolerances, as before the split)
from .hdf5 import HDF5_SIGNATURE, from_bytes, parse_schema, to_bytes
from .kinds import KINDS, READERS, UV, Plan, Points, Poses, Reach, Run, Strokes, Surface, runs_length, \
    sequence_run_points
from .provenance import DIGEST_ATTR, content_digest, make_provenance, sha256_bytes
from .schema import _UNIT_BOUND, STRING_DTYPE_TAG, Artifact, Values, attribute, dataset, group
from .store import load, read_artifact, read_bytes, save, write_atomic
from ..errors import ArtifactError  # noqa: F401  (artifacts.ArtifactError, as before the split)

__all__ = ["HDF5_SIGNATURE", "from_bytes", "parse_schema", "to_bytes", "KINDS", "READERS", "UV", "Plan", "Points",
           "Poses", "Reach", "Run", "Strokes", "Surface", "runs_length", "sequence_run_points", "DIGEST_ATTR",
           "content_digest", "make_provenance", "sha256_bytes", "_UNIT_BOUND", "STRING_DTYPE_TAG", "Artifact",
           "Values", "attribute", "dataset", "group", "load", "read_artifact", "read_bytes", "save", "write_atomic"]
