"""Sweep specifications: a base scenario, the parameters to vary, and the runs they make.

A spec is YAML::

    scenario: paper_sim2            # a file, a bundled name or FILE:NAME
    parameters:
      - {key: initial_heading_deg, linspace: [0, 330, 12]}
      - {key: controller.stability_weight, values: [0.0, 0.05, 0.5]}
      - {key: payload.mass, uniform: [0.0, 2.0]}
      - {key: simulation.faults.delay_periods, choice: [1, 2]}
    samples: 20                     # draws of the `uniform` and `choice` parameters per grid point
    seed: 1
    variants:                       # optional: every run once per variant, the same draws
      stc: {}
      no_stc: {controller.enforce_stc: false}

Keys are dotted scenario keys; `name[i]` picks one entry of a list
(`initial_arm_deg[1]`), and `path.direction_deg` turns the path's horizontal
displacement to that world heading (degrees), keeping its length, as
`simulation.faults.push.direction_deg` turns the push's horizontal force (set its
size first, with `simulation.faults.push.force[0]`) and
`simulation.faults.centre_of_mass_offset.direction_deg` the centre of mass's offset. A `choice`
key draws one of its values at random, as `uniform` draws a number. A variant's keys are set
after the parameters'; its name is the run's `variant`. Every run is checked
before any starts: its scenario must load, and the values must pass the checks
of the fields they set.
"""

import dataclasses
import hashlib
import itertools
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_load, yaml_load_typed

from stc_drake.config.checks import check_scenario_values
from stc_drake.config.loading import bundled_scenarios_directory, load_scenario
from stc_drake.config.scenario import Scenario
from stc_drake.errors import ScenarioError, SweepError

# A heading key (degrees) and the list whose horizontal part it turns, keeping its length.
DIRECTION_KEYS = {"path.direction_deg": "path.displacement",
                  "simulation.faults.push.direction_deg": "simulation.faults.push.force",
                  "simulation.faults.centre_of_mass_offset.direction_deg": "simulation.faults.centre_of_mass_offset"}
VARIANT = "variant"  # the column of a run's variant
SPEC_KEYS = ("scenario", "parameters", "samples", "seed", "variants")
KINDS = ("values", "linspace", "uniform", "choice")
INDEXED = re.compile(r"^(.*)\[(\d+)\]$")


@dataclass(frozen=True)
class Parameter:
    """One varied key: `values` on a grid, or drawn: uniformly from `bounds` (lo, hi), or one of
    `choices`.

    Attributes:
        key: The dotted scenario key.
        values: The grid's values, or None for a drawn key.
        bounds: (lo, hi) to draw from, or None.
        choices: The values to draw one of, or None.
    """

    key: str
    values: tuple | None = None
    bounds: tuple | None = None
    choices: tuple | None = None

    @property
    def random(self) -> bool:
        """Whether the key is drawn, not on the grid."""
        return self.bounds is not None or self.choices is not None

    def draw(self, rng: np.random.Generator):
        """One draw of a drawn key from `rng`."""
        if self.choices is not None:
            return self.choices[int(rng.integers(len(self.choices)))]
        return float(rng.uniform(*self.bounds))


@dataclass(frozen=True)
class Run:
    """One run of a sweep.

    Attributes:
        values: Its parameter values by key.
        scenario: Its scenario.
        digest: The scenario's hash (`scenario_digest`).
    """

    values: dict
    scenario: Scenario
    digest: str

    def scenario_text(self) -> str:
        """The whole scenario as JSON text, which `scenario_from_text` reads back.

        Returns:
            The text.
        """
        return scenario_text(self.scenario)


@dataclass(frozen=True)
class SweepSpec:
    """A sweep spec, as `load_spec` reads it.

    Attributes:
        source: The base scenario: a file, a bundled name or FILE:NAME.
        parameters: The Parameters, in the spec's order.
        samples: Draws of the `uniform` parameters per grid point.
        seed: The seed of the draws.
        variants: (name, {key: value}) of each variant, in the spec's order; empty for none.
    """

    source: str
    parameters: tuple
    samples: int
    seed: int
    variants: tuple = ()

    @property
    def keys(self):
        """The varied keys, in the spec's order, then `variant` where the spec has variants."""
        return [parameter.key for parameter in self.parameters] + ([VARIANT] if self.variants else [])


def scenario_text(scenario: Scenario) -> str:
    """The whole scenario as JSON text, which `scenario_from_text` reads back.

    Args:
        scenario: The scenario.

    Returns:
        The text, its keys sorted.
    """
    return json.dumps(dataclasses.asdict(scenario), sort_keys=True)


def scenario_from_text(text: str) -> Scenario:
    """The Scenario of `scenario_text`'s text.

    Args:
        text: The text.

    Returns:
        The Scenario.
    """
    return yaml_load_typed(schema=Scenario, data=text, defaults=Scenario())


def scenario_digest(scenario: Scenario) -> str:
    """A hash of the full scenario: two runs with the same one are the same run.

    Args:
        scenario: The scenario.

    Returns:
        16 hexadecimal digits.
    """
    return hashlib.sha256(scenario_text(scenario).encode()).hexdigest()[:16]


def load_spec(path: str | Path) -> SweepSpec:
    """The SweepSpec of a YAML file, or of a bundled one by name (`sweep_heading_direction`).

    Args:
        path: The spec's file, or a bundled spec's name.

    Returns:
        The SweepSpec; its runs are checked by `expand`.

    Raises:
        SweepError: Naming what is wrong.
    """
    path, data = read_spec(path, "sweep")
    return parse_spec(data, str(path))


def read_spec(path: str | Path, kind: str) -> tuple[Path, object]:
    """The file of a spec and its YAML data: `path`, or the bundled `KIND_NAME.yaml` that a bare
    name beginning `KIND_` names.

    Args:
        path: The spec's file, or a bundled spec's name.
        kind: "sweep" or "benchmark", the bundled specs' prefix and the messages' word.

    Returns:
        (the file, its data).

    Raises:
        SweepError: If the file cannot be read or is not YAML.
    """
    path = Path(path)
    bundled = bundled_scenarios_directory() / f"{path.stem}.yaml"
    if not path.is_file() and path.parent == Path(".") and path.stem.startswith(f"{kind}_") and bundled.is_file():
        path = bundled
    try:
        return path, yaml_load(data=path.read_text(encoding="utf-8"))
    except OSError as error:
        raise SweepError(f"{kind} spec '{path}': cannot be read ({error.strerror})") from None
    except Exception as error:  # the YAML parser's own error types
        raise SweepError(f"{kind} spec '{path}': not valid YAML: {' '.join(str(error).split())}") from None


def parse_spec(data, where="sweep spec") -> SweepSpec:
    """The SweepSpec of a spec's YAML data.

    Args:
        data: The data read from YAML.
        where: What the messages call the spec.

    Returns:
        The SweepSpec.

    Raises:
        SweepError: Naming what is wrong.
    """
    if not isinstance(data, dict):
        raise SweepError(f"{where}: expected a mapping with {', '.join(SPEC_KEYS)}")
    for key in data:
        if key not in SPEC_KEYS:
            raise SweepError(f"{where}: unknown key '{key}'; the keys are {', '.join(SPEC_KEYS)}")
    if not isinstance(data.get("scenario"), str):
        raise SweepError(f"{where}: 'scenario' must name a scenario file or bundled scenario")
    entries = data.get("parameters")
    if not isinstance(entries, list) or not entries:
        raise SweepError(f"{where}: 'parameters' must be a list of {{key, values | linspace | uniform}}")
    parameters = [parse_parameter(entry, f"{where}: parameters[{i}]") for i, entry in enumerate(entries)]
    keys = [parameter.key for parameter in parameters]
    if len(set(keys)) != len(keys):
        raise SweepError(f"{where}: a key is varied twice in {keys}")
    samples, seed = data.get("samples", 1), data.get("seed", 0)
    if not (isinstance(samples, int) and not isinstance(samples, bool) and samples >= 1):
        raise SweepError(f"{where}: 'samples' must be a whole number ≥ 1, got {samples!r}")
    if any(p.random for p in parameters) != ("samples" in data):
        raise SweepError(f"{where}: 'samples' goes with 'uniform' and 'choice' parameters, and they with it")
    if not (isinstance(seed, int) and not isinstance(seed, bool)):
        raise SweepError(f"{where}: 'seed' must be a whole number, got {seed!r}")
    return SweepSpec(data["scenario"], tuple(parameters), samples, seed, _variants(data.get("variants"), where))


def _variants(entries, where):
    """The spec's variants: (name, {key: value}) each, in order."""
    if entries is None:
        return ()
    if not isinstance(entries, dict) or not entries:
        raise SweepError(f"{where}: 'variants' must map each variant's name to its {{key: value}}")
    variants = []
    for name, keys in entries.items():
        if not (isinstance(keys, dict) and all(isinstance(key, str) for key in keys)):
            raise SweepError(f"{where}: variants.{name} must be a mapping of scenario keys to values")
        variants.append((str(name), dict(keys)))
    return tuple(variants)


def parse_parameter(entry, where):
    """The Parameter of a spec's entry {key, values | linspace | uniform | choice}; `where` names
    it in the SweepError."""
    if not isinstance(entry, dict) or not isinstance(entry.get("key"), str):
        raise SweepError(f"{where}: expected {{key: NAME, values | linspace | uniform: ...}}")
    kinds = [kind for kind in KINDS if kind in entry]
    unknown = [k for k in entry if k not in ("key", *KINDS)]
    if unknown or len(kinds) != 1:
        raise SweepError(f"{where} ({entry['key']}): give exactly one of {', '.join(KINDS)}"
                         + (f"; unknown {', '.join(map(str, unknown))}" if unknown else ""))
    key, kind, value = entry["key"], kinds[0], entry[kinds[0]]
    if kind in ("values", "choice"):
        if not isinstance(value, list) or not value:
            raise SweepError(f"{where} ({key}): '{kind}' must be a non-empty list")
        return Parameter(key, values=tuple(value)) if kind == "values" else Parameter(key, choices=tuple(value))
    if not (isinstance(value, list) and all(_is_number(v) for v in value)):
        raise SweepError(f"{where} ({key}): '{kind}' must be a list of numbers")
    if kind == "linspace":
        if len(value) != 3 or not float(value[2]).is_integer() or value[2] < 1:
            raise SweepError(f"{where} ({key}): 'linspace' is [start, stop, count ≥ 1]")
        return Parameter(key, values=tuple(float(v) for v in np.linspace(value[0], value[1], int(value[2]))))
    if len(value) != 2 or not value[0] <= value[1]:
        raise SweepError(f"{where} ({key}): 'uniform' is [low, high] with low ≤ high")
    return Parameter(key, bounds=(float(value[0]), float(value[1])))


def _is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def expand(spec: SweepSpec) -> list[Run]:
    """Every run of the spec, checked.

    Args:
        spec: The sweep spec.

    Returns:
        Its runs: every grid point, `samples` draws at each.

    Raises:
        SweepError: Naming the first bad key or value.
    """
    try:
        base = load_scenario(spec.source)
    except ScenarioError as error:
        raise SweepError(f"scenario: {error}") from None
    grid = [p for p in spec.parameters if not p.random]
    drawn = [p for p in spec.parameters if p.random]
    rng = np.random.default_rng(spec.seed)
    runs = []
    for point in itertools.product(*(p.values for p in grid)):
        for _ in range(spec.samples):
            values = dict(zip((p.key for p in grid), point))
            values.update({p.key: p.draw(rng) for p in drawn})
            values = {p.key: values[p.key] for p in spec.parameters}  # in the spec's order
            for name, keys in spec.variants or ((None, {}),):
                scenario = _scenario_of(spec.source, base, {**values, **keys})
                named = values if name is None else {**values, VARIANT: name}
                runs.append(Run(named, scenario, scenario_digest(scenario)))
    return runs


def _scenario_of(source, base, values):
    overrides, lists = [], {}  # lists: each list's entries as the run's earlier indexed keys left them
    for key, value in values.items():
        overrides.append(override_text(base, key, value, lists))
    try:
        scenario = load_scenario(source, overrides=overrides)
        check_scenario_values(scenario)  # every value that needs no robot model, before any task
    except (ScenarioError, ValueError) as error:
        named = ", ".join(f"{key} = {value!r}" for key, value in values.items())
        raise SweepError(f"the run with {named}: {error}") from None
    return scenario


def override_text(base, key, value, lists):
    """The `--set` text that gives `key` the `value` in the base scenario; `lists` keeps the
    lists that indexed keys have set so far, so that two entries of one list both hold."""
    if key in DIRECTION_KEYS:
        if not _is_number(value):
            raise SweepError(f"{key}: must be a number of degrees, got {value!r}")
        name = DIRECTION_KEYS[key]
        d = np.asarray(lists.get(name, _value_at(base, name)), dtype=float)
        length, angle = math.hypot(d[0], d[1]), math.radians(value)
        lists[name] = [length * math.cos(angle), length * math.sin(angle), float(d[2])]
        return f"{name}={json.dumps(lists[name])}"
    match = INDEXED.match(key)
    if match:
        name, index = match.group(1), int(match.group(2))
        current = _value_at(base, name, key)
        if not isinstance(current, list) or index >= len(current):
            raise SweepError(f"{key}: '{name}' is no list with an entry {index}")
        entries = lists.setdefault(name, list(current))
        entries[index] = value
        return f"{name}={json.dumps(entries)}"
    return f"{key}={json.dumps(value)}"


def _value_at(base, name, key=None):
    """The base scenario's value at the dotted `name` (for the sweep's `key`, named in the error)."""
    current = base
    for part in name.split("."):
        if not hasattr(current, part):
            raise SweepError(f"{key or name}: the scenario has no key '{name}'")
        current = getattr(current, part)
    return current
