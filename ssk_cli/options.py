"""One options object per stage: each option's default, unit, help text and check, declared once.

A stage's options are a frozen dataclass whose fields are made with :func:`option` (the model is
Open3D's ``ICPConvergenceCriteria``: the knobs of one algorithm in one object). From that one
declaration

- the core takes the object (``plan_cover(poses, reach, CoverOptions(...))``) and checks it with
  :meth:`Options.check` (types, finiteness, ranges, choices, then the class's own
  :meth:`Options.check_together` for rules across fields);
- the CLI generates its typer options (``cli.common.options_into``): flag, metavar, help and
  default come from here, so ``--help`` and the core cannot disagree;
- provenance records :meth:`Options.parameters`;
- ``docs/options.md`` is generated from :func:`describe` (``python docs/make_options.py``).

A message names an option as `` `keyword` ``; the CLI prints it as the running command's flag
(:func:`ssk_cli.errors.name_options`). Pure Python: no typer here.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import typing
from dataclasses import dataclass
from typing import Any, Callable, Sequence

from .errors import UsageError

#: metadata key of an option's :class:`Spec` in its dataclass field
_KEY = "ssk_option"


@dataclass(frozen=True)
class Spec:
    """What the CLI and the docs need to know of one option besides its default.

    help : the help text (states the unit and what the default means)
    flag : the long flag (``--model-error``), a boolean's ``--on/--off`` pair, or None for an
           option of the Python API only
    metavar : the value's placeholder with its unit (``M``, ``M/S``, ``ZMIN,ZMAX``)
    choices : the allowed values of a text option (compared lower-cased)
    low, high : the closed range of a number (None = unbounded); ``low_open`` / ``high_open``:
            that end excluded
    parse : text → value for options given as text on the command line (``"0,1"`` → (0.0, 1.0));
            it raises UsageError naming the option. Applied by :meth:`Options.check` to str values.
    multiple : the flag may be repeated (``--layer A --layer B``); the value is a tuple of the
            items (each text item parsed by ``parse``), None or empty = not given
    """

    help: str
    flag: str | None = None
    metavar: str | None = None
    choices: tuple[str, ...] | None = None
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    parse: Callable[[str], Any] | None = None
    multiple: bool = False


def number_list(text: str, count: int, label: str) -> tuple[float, ...]:
    """``count`` finite numbers from comma-separated ``text`` (blanks ignored); a UsageError
    naming ``label`` (a flag, or a field name in backquotes) otherwise. The one parser of
    number lists, for the options' ``parse`` and the CLI's own flags."""
    parts = [p for p in str(text).replace(" ", "").split(",") if p != ""]
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise UsageError(f"{label} expects {count} comma-separated numbers, got '{text}'") from None
    if len(values) != count:
        raise UsageError(f"{label} expects {count} comma-separated numbers, got {len(values)} in '{text}'")
    if not all(math.isfinite(v) for v in values):
        raise UsageError(f"{label} values must be finite, got '{text}'")
    return values


def option(default: Any, help: str, *, flag: str | None = None, metavar: str | None = None,
           choices: Sequence[str] | None = None, low: float | None = None, high: float | None = None,
           low_open: bool = False, high_open: bool = False, parse: Callable[[str], Any] | None = None,
           multiple: bool = False) -> Any:
    """A dataclass field of a stage's options with its :class:`Spec` (see there for the arguments)."""
    spec = Spec(help=help, flag=flag, metavar=metavar, choices=tuple(choices) if choices else None,
                low=low, high=high, low_open=low_open, high_open=high_open, parse=parse, multiple=multiple)
    return dataclasses.field(default=default, metadata={_KEY: spec})


def spec_of(field: dataclasses.Field) -> Spec:
    """The :class:`Spec` of an options field (a field made without :func:`option` has a bare one)."""
    return field.metadata.get(_KEY) or Spec(help="")


def base_type(annotation: Any) -> tuple[type, bool]:
    """(the option's value type, whether None is allowed) from a field annotation such as
    ``float | None`` or ``Optional[tuple[float, float]]``."""
    args = typing.get_args(annotation)
    if args and type(None) in args:
        rest = [a for a in args if a is not type(None)]
        inner = rest[0] if len(rest) == 1 else Any
        return (typing.get_origin(inner) or inner), True
    return (typing.get_origin(annotation) or annotation), False


class Options:
    """Base of every stage's options dataclass (``@dataclass(frozen=True) class XOptions(Options)``)."""

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        clash = sorted(name for name in cls.__dict__.get("__annotations__", {}) if hasattr(Options, name))
        if clash:       # a field named like a method would hide it (``check`` as an option)
            raise TypeError(f"{cls.__name__}: option names {clash} are names of Options' methods")

    @classmethod
    def fields(cls) -> tuple[dataclasses.Field, ...]:
        return dataclasses.fields(cls)

    @classmethod
    def types(cls) -> dict[str, Any]:
        """keyword → resolved annotation (the dataclasses are declared with postponed annotations)."""
        return typing.get_type_hints(cls)

    @classmethod
    def of(cls, options: "Options | None" = None, **overrides: Any):
        """``options`` (default: the defaults) with ``overrides`` replaced, checked. Unknown keywords
        are a TypeError, as for any Python call."""
        base = options if options is not None else cls()
        if not isinstance(base, cls):
            raise TypeError(f"expected {cls.__name__}, got {type(base).__name__}")
        return (dataclasses.replace(base, **overrides) if overrides else base).check()

    def check(self):
        """This object with text options parsed and choices lower-cased, after checking every field
        against its declaration: UsageError naming the option otherwise."""
        hints = self.types()
        values = {}
        for field in self.fields():
            values[field.name] = _checked(field.name, getattr(self, field.name), spec_of(field), hints[field.name])
        checked = dataclasses.replace(self, **values)
        checked.check_together()
        return checked

    def check_together(self) -> None:
        """Rules across fields (a subclass overrides it); raise UsageError naming the options."""

    def parameters(self) -> dict:
        """The options as JSON-able provenance parameters (tuples as lists)."""
        out = {}
        for field in self.fields():
            value = getattr(self, field.name)
            out[field.name] = list(value) if isinstance(value, tuple) else value
        return out


def _checked(name: str, value: Any, spec: Spec, annotation: Any) -> Any:
    """``value`` of option ``name`` parsed and checked against its type and :class:`Spec`."""
    kind, optional = base_type(annotation)
    if value is None:
        if optional:
            return None
        raise UsageError(f"`{name}` needs a value")
    if spec.multiple:
        return _items(name, value, spec)
    if isinstance(value, str) and spec.parse is not None:
        value = spec.parse(value)
    if kind is bool:
        if not isinstance(value, bool):
            raise UsageError(f"`{name}` must be true or false, got {value!r}")
        return value
    if kind in (int, float):
        if isinstance(value, bool) or not isinstance(value, numbers.Real):     # numpy scalars too
            raise UsageError(f"`{name}` must be a number, got {value!r}")
        if kind is int and float(value) != int(value):
            raise UsageError(f"`{name}` must be a whole number, got {value!r}")
        value = kind(value)
        if not math.isfinite(value):
            raise UsageError(f"`{name}` must be a finite number, got {value!r}")
        _in_range(name, value, spec)
        return value
    if kind is str:
        if not isinstance(value, str):
            raise UsageError(f"`{name}` must be text, got {value!r}")
        if spec.choices is not None:
            value = value.lower()
            if value not in spec.choices:
                raise UsageError(f"`{name}` must be {_one_of(spec.choices)}, got '{value}'")
        return value
    if kind is tuple and isinstance(value, (tuple, list)):
        rows = _row_length(annotation)
        if rows is not None:        # a tuple of number rows: a polygon's (u, v) vertices
            return tuple(_numbers(name, row, spec, rows) for row in value)
        return _numbers(name, value, spec, _tuple_length(annotation))
    return value


def _numbers(name: str, value: Any, spec: Spec, length: int | None) -> tuple[float, ...]:
    """``value`` as a tuple of finite floats in the option's range, of ``length`` items when given."""
    if not hasattr(value, "__len__"):
        raise UsageError(f"`{name}` wants {length or 'some'} numbers, got {value!r}")
    if length is not None and len(value) != length:
        raise UsageError(f"`{name}` wants {length} numbers, got {len(value)}")
    try:
        floats = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise UsageError(f"`{name}` must hold numbers, got {value!r}") from None
    if not all(math.isfinite(v) for v in floats):
        raise UsageError(f"`{name}` must hold finite numbers, got {','.join(f'{v:g}' for v in floats)}")
    for v in floats:
        _in_range(name, v, spec)
    return floats


def _items(name: str, value: Any, spec: Spec) -> tuple | None:
    """The items of a repeated option ``name`` as a tuple (text items parsed, number sequences as
    float tuples); None when there are none."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (tuple, list)):
        value = (value,)
    items = []
    for item in value:
        if isinstance(item, str) and spec.parse is not None:
            item = spec.parse(item)
        elif not isinstance(item, str):
            try:
                item = tuple(float(v) for v in item)
            except (TypeError, ValueError):
                raise UsageError(f"`{name}` items must be text or numbers, got {item!r}") from None
        items.append(item)
    return tuple(items) or None


def _tuple_length(annotation: Any) -> int | None:
    """The fixed length of a ``tuple[float, float]`` annotation (inside ``| None`` too); None for
    ``tuple[float, ...]`` or a bare tuple."""
    args = typing.get_args(annotation)
    if args and type(None) in args:
        rest = [a for a in args if a is not type(None)]
        args = typing.get_args(rest[0]) if len(rest) == 1 else ()
    return None if not args or Ellipsis in args else len(args)


def _row_length(annotation: Any) -> int | None:
    """The row length of a ``tuple[tuple[float, float], ...]`` annotation (inside ``| None``
    too); None when the items are numbers."""
    args = typing.get_args(annotation)
    if args and type(None) in args:
        rest = [a for a in args if a is not type(None)]
        args = typing.get_args(rest[0]) if len(rest) == 1 else ()
    if not args or typing.get_origin(args[0]) is not tuple:
        return None
    return _tuple_length(args[0])


def _in_range(name: str, value: float, spec: Spec) -> None:
    low_bad = spec.low is not None and (value <= spec.low if spec.low_open else value < spec.low)
    high_bad = spec.high is not None and (value >= spec.high if spec.high_open else value > spec.high)
    if low_bad or high_bad:
        raise UsageError(f"`{name}` must lie in {_range_text(spec)}, got {value:g}")


def _range_text(spec: Spec) -> str:
    low = "-inf" if spec.low is None else f"{spec.low:g}"
    high = "inf" if spec.high is None else f"{spec.high:g}"
    closed_high = spec.high is not None and not spec.high_open
    return f"{'(' if spec.low_open or spec.low is None else '['}{low}, {high}{']' if closed_high else ')'}"


def _one_of(choices: Sequence[str]) -> str:
    quoted = list(choices)
    return quoted[0] if len(quoted) == 1 else ", ".join(quoted[:-1]) + " or " + quoted[-1]


def parse_pair(name: str, metavar: str = "A,B") -> Callable[[str], tuple[float, float]]:
    """A ``parse`` for an option given as two comma-separated numbers (``"0,1"`` → (0.0, 1.0))."""
    return parse_numbers(name, 2, metavar)


def parse_numbers(name: str, count: int, metavar: str) -> Callable[[str], tuple[float, ...]]:
    """A ``parse`` for ``count`` comma-separated finite numbers; UsageError naming `name`."""
    def parse(text: str) -> tuple[float, ...]:
        parts = [p.strip() for p in str(text).split(",")]
        try:
            values = tuple(float(p) for p in parts)
        except ValueError:
            values = ()
        if len(values) != count or not all(math.isfinite(v) for v in values):
            raise UsageError(f"`{name}` wants {count} comma-separated finite numbers {metavar}, got '{text}'")
        return values
    return parse


def describe(cls: type[Options]) -> list[dict]:
    """One row per option of ``cls`` for the docs: keyword, flag, metavar, default, help and
    ``allowed`` (the checked range ``[0, 0.5]`` or the choices ``greedy, ilp``; '' when only the
    type is checked)."""
    rows = []
    for field in cls.fields():
        spec = spec_of(field)
        allowed = (", ".join(spec.choices) if spec.choices else
                   _range_text(spec) if spec.low is not None or spec.high is not None else "")
        rows.append({"keyword": field.name, "flag": spec.flag, "metavar": spec.metavar,
                     "default": field.default, "help": spec.help, "allowed": allowed})
    return rows
