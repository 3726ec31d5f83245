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


from stc_drake.simulation.contact import check_simulation_config


class ScenarioError(ValueError):
    """A scenario that cannot be run; the message names the offending field."""


def check_yaml_against_schema(data, schema, path=""):
    """Raises ScenarioError for the first key or value of `data` that `schema` does not admit."""
    if not isinstance(data, dict):
        raise ScenarioError(f"{path or 'the scenario'}: expected a mapping of keys, got {_shown(data)}")
    hints = typing.get_type_hints(schema)
    names = [f.name for f in dataclasses.fields(schema)]
    for key, value in data.items():
        where = f"{path}.{key}" if path else str(key)
        if key not in names:
            close = difflib.get_close_matches(str(key), names, n=1)
            hint = f"; did you mean '{close[0]}'?" if close else f"; the keys here are {', '.join(names)}"
            raise ScenarioError(f"{where}: unknown key{hint}")
        _check_value(value, hints[key], where)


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
    """`data` with the texts that spell a number (see `_number`) in number fields made numbers."""
    hints = typing.get_type_hints(schema)
    result = {}
    for key, value in data.items():
        kind = _optional(hints[key]) or hints[key]
        if typing.get_origin(kind) is dict and value:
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


def check_scenario_values(scenario):
    """Raises ScenarioError for a scenario-level value that cannot be simulated.

    The systems check their own parameters (controller.*, path.*, monitor.*,
    robot.*) when they are built, with messages that name the same fields; the
    simulation section is checked here, against the control period.
    """
    _require(scenario.log_period > 0, "log_period", f"must be positive, got {scenario.log_period}")
    try:
        check_simulation_config(scenario.simulation, scenario.controller.period)
    except ValueError as error:
        raise ScenarioError(str(error)) from None
    _require_size(scenario.initial_base_position, 2, "initial_base_position", "(x_t, y_t) in metres")
    _require_size(scenario.external_force, 3, "external_force", "(f_x, f_y, f_z) in newtons, world frame")
    arm = len(scenario.robot.arm_joints)
    _require_size(scenario.initial_arm_deg, arm, "initial_arm_deg",
                  f"one angle per arm joint ({', '.join(scenario.robot.arm_joints)})")


def check_against_model(scenario, robot):
    """Raises ScenarioError where the scenario and its loaded robot model disagree."""
    q0 = scenario.initial_configuration(robot)
    lower, upper = robot.arm_position_limits()
    for joint, value, low, high, scale in zip(robot.arm_joints, q0[3:], lower, upper, robot.arm_scenario_scale):
        if not low <= value <= high:
            unit = "°" if scale != 1.0 else " m"
            raise ScenarioError(
                f"initial_arm_deg: joint '{joint.name()}' starts at {value / scale:.6g}{unit}, outside its "
                f"limits [{low / scale:.6g}{unit}, {high / scale:.6g}{unit}]")


def _require(condition, name, message):
    if not condition:
        raise ScenarioError(f"{name}: {message}")


def _require_size(values, size, name, meaning):
    if len(values) != size:
        raise ScenarioError(f"{name}: needs {size} entries ({meaning}), got {len(values)}")
