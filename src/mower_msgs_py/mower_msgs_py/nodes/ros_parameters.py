"""ROS 2 parameters made from validated parameter dataclasses.

The caller passes the flattened fields of its dataclasses (objects with ``name``, ``kind``,
``default``, ``unit``, ``description``, ``low``, ``high``, ``choices``, ``read_only``: the
core's ``FieldInfo``). Each becomes a declared parameter with a ``ParameterDescriptor``: type,
description with unit, range and read-only flag. A value from a parameter file that does not
fit is reported naming the parameter and the value.

The rule for integers is the core's (``mower_control.parameters``), the same in every entry
point: an integer where a double is declared is taken as that double, from a parameter file
(``as_doubles`` on the overrides before declaring) and over SetParameters (``as_doubles`` in
the node's pre-set callback), as ``mower-sim --params`` and ``--set`` take it.
"""

from __future__ import annotations

from typing import Any, Iterable

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rclpy.exceptions import (InvalidParameterTypeException, InvalidParameterValueException,
                              ParameterException)

from rclpy.node import Node
from rclpy.parameter import Parameter

from mower_msgs_py.errors import StartupParameterError

_TYPES = {float: ParameterType.PARAMETER_DOUBLE, int: ParameterType.PARAMETER_INTEGER,
          bool: ParameterType.PARAMETER_BOOL, str: ParameterType.PARAMETER_STRING}
_TYPE_NAMES = {float: 'a number', int: 'an integer', bool: 'true or false',
               str: 'a string'}


def as_doubles(parameters: list[Parameter], doubles: set[str]) -> list[Parameter]:
    """``parameters`` with every integer value of a parameter named in ``doubles`` (those
    declared double) turned into that double."""
    out = []
    for p in parameters:
        if p.name in doubles and p.type_ == Parameter.Type.INTEGER:
            try:
                p = Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
            except OverflowError:
                pass                 # left an integer: refused as the wrong type, by name
        out.append(p)
    return out


def descriptor(field: Any) -> ParameterDescriptor:
    """The ``ParameterDescriptor`` of one flattened dataclass field."""
    text = f'{field.description} [{field.unit}]'
    if field.choices:
        text += f' One of: {", ".join(field.choices)}.'
    if getattr(field, 'limit', False):
        text += ' A safety limit: while the node runs it may only be tightened.'
    d = ParameterDescriptor(name=field.name, type=_TYPES[field.kind], description=text,
                            read_only=field.read_only)
    if field.kind is float and field.low is not None and field.high is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(field.low),
                                                     to_value=float(field.high), step=0.0)]
    elif field.kind is int and field.low is not None and field.high is not None:
        d.integer_range = [IntegerRange(from_value=int(field.low), to_value=int(field.high),
                                        step=1)]
    return d


def declare_fields(node: Node, fields: Iterable) -> dict[str, Any]:
    """Declare every field on ``node``; return ``{name: value}`` after the overrides (a field
    declared already, by an earlier configure of a managed node, keeps its value).

    Raises
    ------
    StartupParameterError
        When an override has the wrong type or lies outside the declared range.
    """
    values = {}
    fields = list(fields)
    overrides = node._parameter_overrides
    doubles = {f.name for f in fields if f.kind is float}
    for p in as_doubles([overrides[n] for n in doubles if n in overrides], doubles):
        overrides[p.name] = p
    for f in fields:
        if node.has_parameter(f.name):       # a managed node configured before: as it is
            values[f.name] = node.get_parameter(f.name).value
            continue
        default = f.default
        if f.kind is float and isinstance(default, int):
            default = float(default)
        try:
            param = node.declare_parameter(f.name, default, descriptor(f))
        except InvalidParameterTypeException as err:
            raise StartupParameterError(f'{node.get_name()}: parameter {f.name}: expected '
                                        f'{_TYPE_NAMES[f.kind]} ({err})') from None
        except (InvalidParameterValueException, ParameterException) as err:
            raise StartupParameterError(f'{node.get_name()}: parameter {f.name}: {err}') \
                from None
        values[f.name] = param.value
    return values


def changed_values(parameters: Iterable[Parameter]) -> dict[str, Any]:
    """``{name: value}`` of a list of ``rclpy.parameter.Parameter`` (an on-set request)."""
    return {p.name: p.value for p in parameters}
