"""ROS 2 parameter files read as rcl reads them (no rclpy here).

A node reads ``--params-file`` with rcl's own parser (``rcl_yaml_param_parser``), which resolves
every unquoted scalar itself, in this order:

1. a boolean word: ``y``, ``yes``, ``true``, ``on`` and ``n``, ``no``, ``false``, ``off`` (each
   in lower case, capitalised or upper case; ``Y``/``N`` too);
2. an integer, as C's ``strtol(text, 0)`` reads the whole text: decimal, ``0x`` hexadecimal or
   ``0``-prefixed octal, within int64;
3. a double, as C's ``strtod`` reads the whole text (``1e3``, ``.5``, ``-0.0``, ``inf``,
   ``nan``, hexadecimal floats), or YAML's ``.inf``/``.nan``; a value ``strtod`` cannot hold
   (``1e999``, ``1e-999``) is not a double;
4. anything else is a string; a quoted scalar is always a string.

PyYAML follows YAML 1.1 instead (``1e3`` is a string there, ``1_000`` an integer, ``on`` a
boolean but ``y`` a string), so the project reads and merges its files with ``RclLoader``:
what ``mower-sim`` and ``mower-launch`` check is what the nodes will get.
"""

from __future__ import annotations

import math
import re
import sys
from pathlib import Path
from typing import Any

import yaml

from mower_control.errors import ParameterError

_TRUE = {'Y', 'y', 'yes', 'Yes', 'YES', 'true', 'True', 'TRUE', 'on', 'On', 'ON'}
_FALSE = {'N', 'n', 'no', 'No', 'NO', 'false', 'False', 'FALSE', 'off', 'Off', 'OFF'}
_INTEGER = re.compile(r'[+-]?(?:0[xX][0-9a-fA-F]+|0[0-7]*|[1-9][0-9]*)')
_DECIMAL = re.compile(r'[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?')
_HEXADECIMAL = re.compile(r'[+-]?0[xX](?:[0-9a-fA-F]+\.?[0-9a-fA-F]*|\.[0-9a-fA-F]+)'
                          r'(?:[pP][+-]?[0-9]+)?')
_INF_NAN = re.compile(r'[+-]?(?:inf(?:inity)?|nan(?:\([0-9A-Za-z_]*\))?)', re.IGNORECASE)
_YAML_INF_NAN = {f'{sign}.{word}' for sign in ('', '+', '-') for word in ('inf', 'Inf', 'INF')}
_YAML_INF_NAN |= {'.nan', '.NaN', '.NAN'}
INT64_MIN, INT64_MAX = -2 ** 63, 2 ** 63 - 1


def _strtol(text: str) -> int:
    sign = -1 if text.startswith('-') else 1
    digits = text.lstrip('+-')
    if digits[:2] in ('0x', '0X'):
        return sign * int(digits[2:], 16)
    if len(digits) > 1 and digits.startswith('0'):
        return sign * int(digits, 8)
    return sign * int(digits)


def _strtod(text: str) -> float | None:
    """What ``strtod`` makes of the whole ``text``, None if it does not take it all or the
    value is out of a double's range (ERANGE)."""
    if _INF_NAN.fullmatch(text):
        negative = text.startswith('-')
        value = math.inf if 'inf' in text.lower() else math.nan
        return -value if negative else value
    if _HEXADECIMAL.fullmatch(text):
        body = text.lstrip('+-')
        value = float.fromhex(body if 'p' in body.lower() else body + 'p0')
        value = -value if text.startswith('-') else value
    elif _DECIMAL.fullmatch(text):
        value = float(text)
    else:
        return None
    mantissa_nonzero = any(c in '123456789abcdefABCDEF' for c in
                           re.split(r'[eEpP]', text.lstrip('+-').removeprefix('0x')
                                    .removeprefix('0X'))[0])
    if math.isinf(value) or (mantissa_nonzero and abs(value) < sys.float_info.min):
        return None                      # overflow or underflow: strtod sets ERANGE
    return value


def rcl_scalar(text: str) -> bool | int | float | str:
    """The value rcl gives the unquoted scalar ``text`` (see the module doc)."""
    if text in _TRUE:
        return True
    if text in _FALSE:
        return False
    if _INTEGER.fullmatch(text):
        value = _strtol(text)
        if INT64_MIN <= value <= INT64_MAX:
            return value                 # else strtol sets ERANGE and rcl tries a double
    if text in _YAML_INF_NAN:
        word = text.lstrip('+-.').lower()
        special = math.inf if word == 'inf' else math.nan
        return -special if text.startswith('-') else special
    double = _strtod(text)
    return text if double is None else double


class RclLoader(yaml.SafeLoader):
    """A YAML loader whose scalars resolve as rcl resolves them (``rcl_scalar``)."""


# No YAML 1.1 resolution at all: every scalar is constructed as a string first...
RclLoader.yaml_implicit_resolvers = {}


def _construct_scalar(loader: RclLoader, node: yaml.ScalarNode) -> Any:
    # ...and an unquoted one is then read the way rcl reads it.
    text = loader.construct_scalar(node)
    if node.style is not None:           # quoted (or a block scalar): a string
        return text
    if text == '':
        raise yaml.constructor.ConstructorError(None, None, 'no value', node.start_mark)
    return rcl_scalar(text)


RclLoader.add_constructor('tag:yaml.org,2002:str', _construct_scalar)


def load(text: str, source: str) -> Any:
    """Parse ``text`` (from ``source``, for messages) with ``RclLoader``; a syntax error is a
    ``ParameterError`` naming ``source:line:column``."""
    if any(isinstance(e, yaml.AliasEvent) for e in _events(text, source)):
        raise ParameterError(f'{source}: YAML aliases (*name) are not supported by ROS 2 '
                             'parameter files; write the values out')
    try:
        return yaml.load(text, Loader=RclLoader)
    except yaml.MarkedYAMLError as err:
        raise ParameterError(_located(source, err)) from None
    except ValueError:       # Python refuses to parse an integer of over 4300 digits
        raise ParameterError(f'{source}: an integer of more than '
                             f'{sys.get_int_max_str_digits()} digits: no parameter holds a '
                             'number that large') from None


def _events(text: str, source: str) -> list:
    try:
        return list(yaml.parse(text, Loader=RclLoader))
    except yaml.MarkedYAMLError as err:
        raise ParameterError(_located(source, err)) from None


def _located(source: str, err: yaml.MarkedYAMLError) -> str:
    mark = err.problem_mark or err.context_mark
    where = f'{source}:{mark.line + 1}:{mark.column + 1}' if mark is not None else source
    what = ' '.join(p for p in (err.context, err.problem) if p)
    return f'{where}: YAML: {what}'


def read_text(path: Path) -> str:
    """The text of a parameter file; a missing file or a folder is a ``ParameterError``."""
    path = Path(path)
    if path.is_dir():
        raise ParameterError(f'{path}: is a folder, not a parameter file')
    try:
        return path.read_text()
    except FileNotFoundError:
        raise ParameterError(f'{path}: no such parameter file') from None
    except (OSError, UnicodeDecodeError) as err:
        raise ParameterError(f'{path}: cannot be read ({err})') from None
