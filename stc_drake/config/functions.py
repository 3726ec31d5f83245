"""A function named in a setting as `module:function` (a planner, a scenario generator of one's own)."""

import importlib


def import_function(name: str):
    """The function `name` (`module:function`, the module importable) names.

    Args:
        name: `module:function`.

    Returns:
        The function.

    Raises:
        ValueError: Naming the module that cannot be imported, or the function it lacks.
    """
    module_name, _, function_name = name.partition(":")
    try:
        module = importlib.import_module(module_name)
    except Exception as error:  # whatever the module raises on import
        raise ValueError(f"cannot import {module_name} ({type(error).__name__}: {error})") from None
    function = getattr(module, function_name, None)
    if not callable(function):
        raise ValueError(f"{module_name} has no function {function_name}")
    return function
