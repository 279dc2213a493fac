"""Declarative parameter fields: one frozen dataclass per component, validated on creation.

Each field carries its unit, a description and an allowed range in its metadata, so that
the same dataclass

* validates itself (``check_fields`` from ``__post_init__``), naming the field and the value,
* is built from nested YAML mappings or dotted keys (``from_mapping``), refusing unknown keys,
* is flattened to dotted ROS parameter names (``flatten_fields``) from which the nodes make
  their ``ParameterDescriptor``s,
* keeps an old name of a renamed field working for one release: a class's ``RENAMED`` maps
  old names to new ones, and an old name is read as the new one with a ``RenamedParameter``
  warning (``renamed_fields`` gives the dotted pairs for the nodes).

The module imports nothing from ROS.
"""

from __future__ import annotations

import dataclasses
import math
import typing
import warnings
from typing import Any, Iterator, Mapping

from mower_control.errors import ParameterError, did_you_mean

_MISSING = dataclasses.MISSING


def spec(default: Any, *, unit: str, description: str, low: float | None = None,
         high: float | None = None, choices: tuple[str, ...] | None = None,
         read_only: bool = False, limit: bool = False) -> Any:
    """Declare a scalar parameter field.

    Parameters
    ----------
    default
        Default value (float, int, bool or str).
    unit
        SI unit, written out (``'rad/s'``, ``'V'``); ``'-'`` for dimensionless.
    description
        One sentence, with the paper's symbol and equation where that helps.
    low, high
        Inclusive bounds of a numeric field; ``None`` is unbounded on that side.
    choices
        Allowed values of a string field.
    read_only
        True for geometry and other values that may not change while a node runs.
    limit
        True for a safety limit (a clamp, a timeout, a bound whose breach stops the robot),
        where smaller is stricter and 0 switches it off: a node lets it be tightened while it
        runs, never loosened or switched off (``loosened``).
    """
    meta = {'unit': unit, 'description': description, 'low': low, 'high': high,
            'choices': choices, 'read_only': read_only, 'limit': limit}
    return dataclasses.field(default=default, metadata=meta)


def group(factory: type, *, description: str) -> Any:
    """Declare a nested parameter group (a dataclass field holding another dataclass)."""
    return dataclasses.field(default_factory=factory,
                             metadata={'description': description, 'group': True})


def _type_of(cls: type, f: dataclasses.Field) -> type:
    hints = typing.get_type_hints(cls)
    return hints[f.name]


def check_fields(obj: Any, prefix: str = '') -> None:
    """Check every scalar field of ``obj`` against its type, range and choices.

    Raises
    ------
    ParameterError
        Naming the dotted field, its value and what is allowed.
    """
    cls = type(obj)
    for f in dataclasses.fields(obj):
        name = prefix + f.name
        value = getattr(obj, f.name)
        if f.metadata.get('group'):
            continue  # a nested dataclass validated itself when it was built
        kind = _type_of(cls, f)
        if kind is float:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(f'{name} = {value!r}: expected a number')
            if not math.isfinite(value):
                raise ParameterError(f'{name} = {value!r}: must be finite')
        elif kind is int:
            if isinstance(value, bool) or not isinstance(value, int):
                raise ParameterError(f'{name} = {value!r}: expected an integer')
        elif kind is bool:
            if not isinstance(value, bool):
                raise ParameterError(f'{name} = {value!r}: expected true or false')
        elif kind is str:
            if not isinstance(value, str):
                raise ParameterError(f'{name} = {value!r}: expected a string')
        low, high = f.metadata.get('low'), f.metadata.get('high')
        unit = f.metadata.get('unit', '')
        if low is not None and value < low:
            raise ParameterError(f'{name} = {value!r}: below the allowed range '
                                 f'[{low}, {high if high is not None else "inf"}] {unit}')
        if high is not None and value > high:
            raise ParameterError(f'{name} = {value!r}: above the allowed range '
                                 f'[{low if low is not None else "-inf"}, {high}] {unit}')
        choices = f.metadata.get('choices')
        if choices is not None and value not in choices:
            raise ParameterError(f'{name} = {value!r}: must be one of {", ".join(choices)}')


def loosened(name: str, old: float, new: float) -> str | None:
    """Why a live change of the safety limit ``name`` from ``old`` to ``new`` is refused,
    or None if it keeps or tightens it. Smaller is stricter and 0 is off, so a tightening is
    ``0 < new <= old``, or any ``new > 0`` while it is off."""
    if new == old or (new > 0.0 and (old == 0.0 or new <= old)):
        return None
    what = 'switch it off' if new == 0.0 else f'raise it to {new!r}'
    return (f'{name} = {old!r} is a safety limit: it may only be tightened while the node runs '
            f'(a smaller value, above 0); to {what}, restart the node with a parameter file')


def _coerce(kind: type, value: Any, name: str = '') -> Any:
    """The one rule for integers, in every entry point (the tools' ``--params`` and
    ``--set``, a node's parameter file and its SetParameters): an integer is accepted where a
    float is declared, as that float (YAML writes ``2`` for ``2.0``); never a bool."""
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        try:
            return float(value)
        except OverflowError:
            digits = int(value.bit_length() * math.log10(2)) + 1
            raise ParameterError(f'{name} = an integer of about {digits} digits: too large '
                                 'for a number') from None
    return value


def _nest(mapping: Mapping[str, Any]) -> dict[str, Any]:
    """Turn dotted keys (``model.damping``) into nested dictionaries."""
    out: dict[str, Any] = {}
    for key, value in mapping.items():
        parts = str(key).split('.')
        node = out
        for part in parts[:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise ParameterError(f'{key}: {part} is both a value and a group')
        if isinstance(value, Mapping):
            node.setdefault(parts[-1], {}).update(_nest(value))
        else:
            node[parts[-1]] = value
    return out


def from_mapping(cls: type, mapping: Mapping[str, Any] | None, prefix: str = '') -> Any:
    """Build ``cls`` from a (nested or dotted) mapping; absent keys keep their defaults.

    Raises
    ------
    ParameterError
        For an unknown key, a wrong type, an out-of-range value or a cross-field violation.
    """
    data = _renamed(cls, _nest(mapping or {}), prefix)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ParameterError(f'unknown parameter {prefix}{unknown[0]}'
                             f'{did_you_mean(unknown[0], fields)}: '
                             f'{cls.__name__} has {", ".join(sorted(fields))}')
    kwargs: dict[str, Any] = {}
    for name, value in data.items():
        f = fields[name]
        if f.metadata.get('group'):
            if not isinstance(value, Mapping):
                raise ParameterError(f'{prefix}{name} = {value!r}: expected a group of values')
            kwargs[name] = from_mapping(_type_of(cls, f), value, prefix + name + '.')
        else:
            if isinstance(value, Mapping):
                raise ParameterError(f'{prefix}{name}: expected a value, got a group')
            kwargs[name] = _coerce(_type_of(cls, f), value, prefix + name)
    try:
        return cls(**kwargs)
    except ParameterError as err:
        if prefix and not str(err).startswith(prefix):
            raise ParameterError(prefix + str(err)) from None
        raise


class RenamedParameter(FutureWarning):
    """An old name of a renamed parameter was used; it is read until the next release."""


def renamed_message(old: str, new: str) -> str:
    return (f'parameter {old} is renamed {new}; the old name is read until the next release, '
            'then refused')


def _renamed(cls: type, data: dict[str, Any], prefix: str) -> dict[str, Any]:
    """``data`` with each old name of ``cls.RENAMED`` read as its new name (warned)."""
    for old, new in getattr(cls, 'RENAMED', {}).items():
        if old in data:
            if new in data:
                raise ParameterError(f'{prefix}{old} and {prefix}{new} are one parameter '
                                     f'(renamed {new}): give it once')
            warnings.warn(renamed_message(prefix + old, prefix + new), RenamedParameter,
                          stacklevel=3)
            data = {(new if k == old else k): v for k, v in data.items()}
    return data


def renamed_fields(cls: type, prefix: str = '') -> dict[str, str]:
    """``{old dotted name: new dotted name}`` of every renamed field of ``cls`` and its groups."""
    out = {prefix + old: prefix + new for old, new in getattr(cls, 'RENAMED', {}).items()}
    for f in dataclasses.fields(cls):
        if f.metadata.get('group'):
            out.update(renamed_fields(_type_of(cls, f), prefix + f.name + '.'))
    return out


class FieldInfo(typing.NamedTuple):
    """One flattened scalar parameter: what a node declares."""

    name: str          # dotted name, e.g. ``model.damping``
    kind: type         # float, int, bool or str
    default: Any
    unit: str
    description: str
    low: float | None
    high: float | None
    choices: tuple[str, ...] | None
    read_only: bool
    limit: bool = False    # a safety limit: only tightened at run time (``loosened``)


def flatten_fields(cls: type, prefix: str = '') -> Iterator[FieldInfo]:
    """Yield every scalar field of ``cls`` (recursing into groups) with its dotted name."""
    for f in dataclasses.fields(cls):
        kind = _type_of(cls, f)
        if f.metadata.get('group'):
            yield from flatten_fields(kind, prefix + f.name + '.')
            continue
        default = f.default if f.default is not _MISSING else None
        m = f.metadata
        yield FieldInfo(prefix + f.name, kind, default, m.get('unit', ''),
                        m.get('description', ''), m.get('low'), m.get('high'),
                        m.get('choices'), bool(m.get('read_only')), bool(m.get('limit')))


def flatten_values(obj: Any, prefix: str = '') -> dict[str, Any]:
    """Return ``{dotted_name: value}`` of every scalar field of a parameter dataclass."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if f.metadata.get('group'):
            out.update(flatten_values(value, prefix + f.name + '.'))
        else:
            out[prefix + f.name] = value
    return out


def replace_dotted(obj: Any, changes: Mapping[str, Any]) -> Any:
    """Return a copy of ``obj`` with dotted fields changed, validated like a fresh build."""
    values = flatten_values(obj)
    for key in changes:
        if key not in values:
            raise ParameterError(f'unknown parameter {key}')
    values.update(changes)
    return from_mapping(type(obj), values)
