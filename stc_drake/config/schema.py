"""Checks of a scenario, each failing with one message that names the field.

The YAML text is checked against the Scenario schema (unknown keys, wrong
types, non-finite numbers) before it is read; the values are checked by the
systems they configure, and against the loaded robot model (names, limits, the
initial configuration).
"""

import dataclasses
import difflib
import math
import typing

from stc_drake.errors import ScenarioError


def check_yaml_against_schema(data, schema, path=""):
    """Checks YAML data against a dataclass schema.

    Args:
        data: The data read from YAML (a mapping for a valid scenario).
        schema: The dataclass (e.g. Scenario) that `data` must fit.
        path: The dotted key of `data` in the whole scenario, for the messages ('' at the top).

    Raises:
        ScenarioError: For the first key or value of `data` that `schema` does not admit.
        TypeError: If `schema` has a field of a type the check does not support.
    """
    if not isinstance(data, dict):
        raise ScenarioError(f"{path or 'the scenario'}: expected a mapping of keys, got {_shown(data)}")
    hints = typing.get_type_hints(schema)
    names = [f.name for f in dataclasses.fields(schema)]
    for key, value in data.items():
        where = f"{path}.{key}" if path else str(key)
        retired = getattr(schema, "RETIRED_KEYS", {})
        if key in retired:
            raise ScenarioError(f"{where}: no longer a key: {retired[key]}")
        if key not in names:
            close = difflib.get_close_matches(str(key), names, n=1)
            hint = f"; did you mean '{close[0]}'?" if close else f"; the keys here are {', '.join(names)}"
            raise ScenarioError(f"{where}: unknown key{_colon_hint(key, value) or hint}")
        _check_value(value, hints[key], where)


def _colon_hint(key, value) -> str:
    """The hint for a key that reads as a YAML flow map's colon without its space: '{position:0.001}'
    is the one key 'position:0.001' with no value. '' for any other key."""
    if not (isinstance(key, str) and value is None and ":" in key.strip(":")):
        return ""
    name, _, rest = key.partition(":")
    return f"; in a YAML flow map, put a space after each colon: {{{name}: {rest}}}"


def _check_value(value, kind, where):
    if dataclasses.is_dataclass(kind):
        check_yaml_against_schema(value, kind, where)
    elif kind is bool:
        if not isinstance(value, bool):
            raise ScenarioError(f"{where}: expected true or false, got {_shown(value)}")
    elif kind is str:
        if not isinstance(value, str):
            raise ScenarioError(f"{where}: expected text, got {_shown(value)}")
    elif kind in (float, int):
        value = _number(value, kind)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ScenarioError(f"{where}: expected a number, got {_shown(value)}")
        if not math.isfinite(value):
            raise ScenarioError(f"{where}: must be finite, got {value}")
        if kind is int and not float(value).is_integer():
            raise ScenarioError(f"{where}: expected a whole number, got {value}")
    elif typing.get_origin(kind) is list:
        if not isinstance(value, list):
            raise ScenarioError(f"{where}: expected a list, got {_shown(value)}")
        (item_kind,) = typing.get_args(kind)
        for i, item in enumerate(value):
            _check_value(item, item_kind, f"{where}[{i}]")
    elif typing.get_origin(kind) is dict:
        if not isinstance(value, dict):
            raise ScenarioError(f"{where}: expected a mapping of names to values, got {_shown(value)}")
        _, item_kind = typing.get_args(kind)
        for name, item in value.items():
            if not isinstance(name, str):
                raise ScenarioError(f"{where}: expected names as keys, got {_shown(name)}")
            if _colon_hint(name, item):
                raise ScenarioError(f"{where}.{name}: a name with no value{_colon_hint(name, item)}")
            _check_value(item, item_kind, f"{where}.{name}")
    elif _optional(kind) is not None:
        if value is not None:
            _check_value(value, _optional(kind), where)
    else:
        raise TypeError(f"{where}: the schema has an unsupported type {kind}")


def _optional(kind):
    """T of Optional[T], else None."""
    arguments = typing.get_args(kind)
    if typing.get_origin(kind) is typing.Union and len(arguments) == 2 and type(None) in arguments:
        return next(a for a in arguments if a is not type(None))
    return None


def _number(value, kind):
    """`value`, or the number a text such as '1e-9' spells: YAML 1.1 reads exponents
    without a decimal point as text, and Drake's typed loader reads them as numbers."""
    if isinstance(value, str):
        try:
            return kind(value)
        except ValueError:
            return value
    return value


def normalise_numbers(data, schema):
    """`data` with the texts that spell a number (see `_number`) in number fields made numbers.

    Args:
        data: YAML data that `check_yaml_against_schema` has admitted.
        schema: The dataclass it fits.

    Returns:
        A new mapping; `data` is not changed.
    """
    hints = typing.get_type_hints(schema)
    result = {}
    for key, value in data.items():
        kind = _optional(hints[key]) or hints[key]
        if value is None:  # an Optional field left at None
            result[key] = value
        elif typing.get_origin(kind) is dict and value:
            item_kind = typing.get_args(kind)[1]
            if item_kind in (float, int):
                value = {name: _number(item, item_kind) for name, item in value.items()}
            elif typing.get_origin(item_kind) is list:
                (inner,) = typing.get_args(item_kind)
                value = {name: [_number(x, inner) for x in item] for name, item in value.items()}
            result[key] = value
        elif dataclasses.is_dataclass(kind):
            result[key] = normalise_numbers(value, kind)
        elif typing.get_origin(kind) is list and typing.get_args(kind)[0] in (float, int):
            result[key] = [_number(item, typing.get_args(kind)[0]) for item in value]
        elif typing.get_origin(kind) is list and typing.get_origin(typing.get_args(kind)[0]) is list:
            (inner,) = typing.get_args(typing.get_args(kind)[0])
            result[key] = [[_number(item, inner) for item in row] for row in value]
        elif kind in (float, int):
            result[key] = _number(value, kind)
        else:
            result[key] = value
    return result


def _shown(value):
    return f"{type(value).__name__} {value!r}"
