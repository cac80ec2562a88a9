"""Regenerate the dataset/attribute tables of docs/formats.md from ssk_cli/artifacts/kinds.py.

Run: .venv/bin/python docs/make_formats.py > docs/formats.md
"""

from __future__ import annotations

import dataclasses

from ssk_cli import artifacts as A

INTRO = """# ssk artifact formats

Every stage of ssk reads and writes one **HDF5 file** per artifact. This page lists what each
kind holds. The tables are generated from `ssk_cli/artifacts/kinds.py` (`docs/make_formats.py`), so
they always match the code; `ssk info FILE --json` prints the same for any file.

## Common to every artifact

| root attribute | meaning |
|---|---|
| `ssk_schema` | `ssk.<kind>/<major>`, e.g. `ssk.points/1`. A reader refuses another kind, or a major version it does not know, with a one-line error. |
| `ssk_version` | the ssk version that wrote the file |
| `provenance` | JSON: `command` (argv), `inputs` (each input's `name` and `sha256`), `parameters`, `seed`, `ssk_version` |
| `ssk_digest` | `sha256:<hex>` over everything the group stores (schema, provenance text, each attribute, each dataset's dtype, shape and bytes, and its groups' digests); a reader refuses a file whose content does not match it. Files written before it have none and are read as before. Every group carries its own. |

A reader takes nothing from outside the file: external links, soft links, external or virtual
dataset storage are refused; so are declared sizes beyond what the file stores or more than
`tolerances.ARTIFACT_MAX_VALUES` numbers, checked before anything is read. `validate()` also checks
that unit vectors (normals, quaternions) are unit within `tolerances.UNIT_TOLERANCE` and that
coordinates in metres stay within `tolerances.PLAUSIBLE_COORDINATE`, and every value against the
"values" column below (declared beside the shape and unit of each field: bounds, an index into a
dimension — `poses:N` is a dimension of the `poses/` group —, the allowed choices, NaN where it
means "not measured"; floats are finite unless NaN is allowed, times within
`tolerances.PLAUSIBLE_DURATION`, forces within `tolerances.PLAUSIBLE_FORCE`). A file breaking one
is refused with one line naming the field. A reach map's `robot` naming a URDF file is read only when
the command's `--robot` names the same file; a map made by `ssk reach --robot FILE` carries the
robot's copy instead (`robot_embedded`, checked against `robot_digest`; docs/robot.md), which the
later stages build the robot from without reading any file the map names.

Conventions (see also `../shared/SPEC.md`, the contract between stages):

- lengths in metres, angles in radians, forces in newtons, times in seconds;
- world frame: z up, floor at z = 0; the robot stands on the side the surface normals point to;
- paper space (2-D drawings): x right, y up, metres at the drawing's physical size (SVG's y-down is flipped);
- quaternions are (x, y, z, w); the pen frame's z axis points out of the pen tip, into the wall (= −normal);
- a base pose is (x, y, yaw) in the world; the base frame has x forward, z up, origin on the floor;
- datasets are stored uncompressed when small and gzip-compressed (level 4, shuffle) above 4096 values;
  string datasets are UTF-8 variable length; no timestamps are stored, so the same input gives the same bytes;
- nested artifacts (a poses file's `surface/`, a plan's `poses/` and `reach/`, a run's `plan/`) are HDF5
  groups with their own `ssk_schema` and the same layout as the standalone file.

Dimension names in shapes (K, N, V, ...) must agree within a file: e.g. every `(N, …)` dataset of a
poses file has the same number of rows.

Versioning: a file's major version changes only when a dataset is renamed, removed or changes meaning;
new optional datasets and attributes are added within a major version (older readers ignore them).
This ssk reads `/1` of every kind; a file of another major is refused with a message naming the
versions it can read.
"""

DTYPES = {"f": "float64", "i": "int64", "b": "bool", "str": "UTF-8 string"}


def values(m: dict, is_float: bool) -> str:
    """The field's declared values (artifacts.Values), as validate() checks them."""
    parts = []
    for spec in m.get("values", ()):
        text = spec.text()
        if spec.cols is not None:
            stop = spec.cols.stop - 1 if spec.cols.stop is not None else "…"
            cols = str(spec.cols.start) if stop == spec.cols.start else f"{spec.cols.start}..{stop}"
            text = f"column {cols}: {text}"
        parts.append(text)
    if is_float and not any(s.nan for s in m.get("values", ())):
        parts.insert(0, "finite")
    return "; ".join(parts) or "—"


def table(cls) -> str:
    lines = [f"## `ssk.{cls.kind}/{cls.major}` — {cls.__doc__.strip().splitlines()[0]}", ""]
    lines += ["| dataset | shape | type | unit | values | required | meaning |", "|---|---|---|---|---|---|---|"]
    for f in cls.fields_by_role("dataset"):
        m = f.metadata
        shape = "(" + ", ".join(str(d) for d in m["shape"]) + ")"
        lines.append(f"| `{f.name}` | {shape} | {DTYPES[m['dtype']]} | {m['unit'] or '—'} | "
                     f"{values(m, m['dtype'] == 'f')} | {'no' if m['optional'] else 'yes'} | {m['doc']} |")
    attrs = cls.fields_by_role("attribute")
    if attrs:
        lines += ["", "| attribute | type | unit | values | default | meaning |", "|---|---|---|---|---|---|"]
        for f in attrs:
            m = f.metadata
            default = "required" if f.default is dataclasses.MISSING else repr(f.default)
            lines.append(f"| `{f.name}` | {m['type'].__name__} | {m['unit'] or '—'} | {values(m, m['type'] is float)} | "
                         f"{default} | {m['doc']} |")
    groups = cls.fields_by_role("group")
    if groups:
        lines += ["", "| group | holds | required |", "|---|---|---|"]
        for f in groups:
            holds = f.type if isinstance(f.type, str) else f.type.__name__
            lines.append(f"| `{f.name}/` | {holds} | {'no' if f.metadata['optional'] else 'yes'} |")
    return "\n".join(lines)


def main() -> None:
    print(INTRO)
    for cls in A.KINDS.values():
        print(table(cls))
        print()
    print(PEN)


PEN = """## Pen recordings (input of `ssk strokes`)

A tablet recording is JSON:

```json
{"units": "mm", "dpi": 96, "y_down": true,
 "strokes": [[[x, y, pressure, t], [x, y, pressure, t], ...], ...]}
```

- `units`: `"mm"`, `"px"` (then `dpi`, default 96) or `"m"`;
- `y_down`: true when y grows downwards (screen coordinates); ssk flips it to paper space;
- `strokes`: one list of samples per pen-down stroke; each sample is `[x, y, pressure]` or
  `[x, y, pressure, t]` with pressure in [0, 1] and t in seconds (optional).

`assets/drawings/` ships an example.
"""

if __name__ == "__main__":
    main()
