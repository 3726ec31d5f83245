"""Reading scenarios: YAML files, bundled names, `FILE:NAME` and `--set` overrides.

Read with Drake's `yaml_load_typed`: unknown keys fail with their name, and
anything left out keeps the Scenario's defaults.

A relative file path in a scenario (`model_url: bot.urdf`, a `packages` folder) is read from
the folder of the file that writes it, as Drake reads a path in a package.xml or a model
directive, and one in a `--set` override from the current folder, as a shell reads it; both
are made absolute when the scenario is loaded, so that a Scenario carried elsewhere (a Dask
worker, a saved result) still finds them. A Scenario made in Python is left as it is.
`package://` and `file://` URLs and absolute paths are never changed.
"""

import dataclasses
import difflib
import os
import warnings
from collections.abc import Iterable
from pathlib import Path

from pydrake.common.yaml import yaml_dump, yaml_load, yaml_load_typed

from stc_drake.config.data_files import package_data_directory
from stc_drake.config.scenario import Scenario
from stc_drake.config.schema import check_yaml_against_schema, normalise_numbers
from stc_drake.errors import ScenarioError, ScenarioNotice


def load_scenario(source: str | Path, defaults: Scenario | None = None, *, overrides: Iterable[str] = (),
                  name: str | None = None) -> Scenario:
    """The Scenario of a file, a bundled scenario's name, or `FILE:NAME`.

    A file holding named scenarios is a mapping of names to scenarios; pick one
    with `name` or `FILE:NAME`.

    Args:
        source: A scenario file, a bundled scenario's name (`paper_sim1`), or
            `FILE:NAME` for one of the named scenarios a file holds.
        defaults: The Scenario that the keys the file leaves out come from
            (default: `Scenario()`).
        overrides: `key.path=value` texts (`controller.period=0.005`), each value
            read as YAML, typed and checked as in the file.
        name: The named scenario to pick from a file of named scenarios.

    Returns:
        The Scenario, its relative file paths made absolute (module docstring): the file's
        against the file's folder, the overrides' against the current folder.

    Raises:
        ScenarioError: (a ValueError) naming the file and the offending key.
    """
    path, name = _source_and_name(source, name)
    data = _read_yaml(path)
    data = _select_named(data, path, name)
    label = f"scenario file '{path}'" + (f", scenario '{name}'" if name else "")
    try:
        check_yaml_against_schema(data, Scenario)
    except ScenarioError as error:
        raise ScenarioError(f"{label}: {error}") from None
    absolute_paths(data, Path(path).absolute().parent)
    for override in overrides:
        _merge(data, absolute_paths(_parse_override(override), Path.cwd()))
    try:
        check_yaml_against_schema(data, Scenario)
    except ScenarioError as error:
        raise ScenarioError(f"--set: {error}") from None
    text = yaml_dump(normalise_numbers(data, Scenario)) if data else "{}"
    return yaml_load_typed(schema=Scenario, data=text, defaults=defaults or Scenario())


def absolute_paths(data: dict, folder: Path) -> dict:
    """Makes the relative file paths of a scenario's YAML data absolute against `folder`.

    The file paths are `model_url` where it is no URL and the folders of `packages`; a
    leading `~` is the user's home. Anything that is not text is left for the schema check.

    Args:
        data: A scenario's YAML data, or part of one from the top (an override); changed in place.
        folder: The folder the paths are relative to.

    Returns:
        `data`.
    """
    if isinstance(data.get("model_url"), str) and "://" not in data["model_url"]:
        data["model_url"] = _absolute(data["model_url"], folder)
    packages = data.get("packages")
    if isinstance(packages, dict):
        for package, package_folder in packages.items():
            if isinstance(package_folder, str):
                packages[package] = _absolute(package_folder, folder)
    return data


def _absolute(text, folder):
    """The path `text` made absolute against `folder`, `.` and `..` taken out; empty text as it is."""
    if not text.strip():
        return text
    return os.path.normpath(folder / Path(text).expanduser())


def resolve_scenario(name: str | Path) -> Path:
    """A scenario file's path: `name` if it is a file, else the bundled scenario of that name.

    Args:
        name: A file path, or a bundled scenario's name (with or without `.yaml`).

    Returns:
        The scenario file's path.

    Raises:
        ScenarioError: If `name` is neither a file nor a bundled scenario; the message
            lists the bundled ones.
    """
    path = Path(name)
    if path.is_file():
        return path
    bundled = bundled_scenarios_directory() / f"{path.stem}.yaml"
    if path.suffix in ("", ".yaml") and path.parent == Path(".") and bundled.is_file():
        return bundled
    known = bundled_scenario_names()
    kind = "is a folder, not a scenario file" if path.is_dir() else "is no scenario file"
    raise ScenarioError(f"'{name}' {kind} (bundled scenarios: {', '.join(known)})")


def scenario_label(source: str | Path) -> str:
    """A short name for a scenario source: NAME of FILE:NAME, else the file's stem.

    Args:
        source: A scenario source, as `load_scenario` takes it.

    Returns:
        The label.

    Raises:
        ScenarioError: If `source` names no scenario file.
    """
    path, name = _source_and_name(source, None)
    return name or Path(str(source)).stem


def _source_and_name(source, name):
    """(path, scenario name) of `source`: a file or bundled name, or FILE:NAME."""
    text = str(source)
    if name is None and ":" in text and not Path(text).is_file():
        file_part, _, name_part = text.rpartition(":")
        try:
            return resolve_scenario(file_part), name_part
        except ScenarioError:
            pass
    return resolve_scenario(text), name


def _read_yaml(path):
    """The YAML data of a scenario file, {} for one with nothing but comments."""
    try:
        raw = path.read_bytes()
    except OSError as error:
        raise ScenarioError(f"scenario file '{path}': cannot be read ({error.strerror})") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ScenarioError(f"scenario file '{path}': not UTF-8 text; is it a binary file?") from None
    if "\x00" in text:
        raise ScenarioError(f"scenario file '{path}': holds NUL bytes; is it a binary file?")
    try:
        data = yaml_load(data=text) if text.strip() else None
    except Exception as error:  # the YAML parser's own error types
        raise ScenarioError(f"scenario file '{path}': not valid YAML: {_first_line(error)}") from None
    if data is None:
        warnings.warn(ScenarioNotice(f"scenario file '{path}' is empty: every key has its default"),
                      stacklevel=4)
        return {}
    return data


def _select_named(data, path, name):
    """The named scenario `name` of a file of named scenarios, or `data` itself."""
    fields = [f.name for f in dataclasses.fields(Scenario)]
    # A misspelt key (contoller) is a scenario's, to be reported as such, not a scenario's name.
    named = (isinstance(data, dict) and data and all(isinstance(value, dict) for value in data.values())
             and not any(difflib.get_close_matches(str(key), fields, n=1, cutoff=0.8) for key in data))
    if name is None:
        if named:
            raise ScenarioError(f"scenario file '{path}' holds named scenarios ({', '.join(data)}): "
                                f"pick one as {path}:NAME")
        return data
    if not named:
        raise ScenarioError(f"scenario file '{path}' holds one scenario, not named ones, so it has no '{name}'")
    if name not in data:
        raise ScenarioError(f"scenario file '{path}' has no scenario '{name}'; it has {', '.join(data)}")
    return data[name]


def _parse_override(text):
    """{a: {b: value}} of the override text `a.b=value`, the value read as YAML."""
    key, equals, value = text.partition("=")
    if not equals or not key.strip() or any(not part for part in key.strip().split(".")):
        raise ScenarioError(f"--set: expected KEY=VALUE with KEY like controller.period, got '{text}'")
    try:
        parsed = yaml_load(data=f"value: {value}")["value"] if value.strip() else None
    except Exception as error:  # the YAML parser's own error types
        raise ScenarioError(f"--set {key}: the value '{value}' is not valid YAML: {_first_line(error)}") from None
    if parsed is None:
        raise ScenarioError(f"--set {key}: needs a value")
    nested = parsed
    for part in reversed(key.strip().split(".")):
        nested = {part: nested}
    return nested


def _merge(data, change):
    for key, value in change.items():
        if isinstance(value, dict) and isinstance(data.get(key), dict):
            _merge(data[key], value)
        else:
            data[key] = value


def _first_line(error):
    return " ".join(str(error).split())


def bundled_scenario_names() -> list[str]:
    """The names of the bundled scenario files, sorted (the sweep specs beside them left out)."""
    return sorted(p.stem for p in bundled_scenarios_directory().glob("*.yaml") if not p.stem.startswith("sweep_"))


def bundled_scenarios_directory() -> Path:
    """The folder of the scenario files shipped with stc_drake (the paper's runs).

    Returns:
        The folder.
    """
    return package_data_directory("scenarios", "diagrams")
