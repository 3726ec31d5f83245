"""Benchmark specifications: planners × scenarios × fault classes, and the runs they make.

A spec is YAML::

    seed: 36
    planners:                        # each: a name, the planner it runs, scenario overrides
      - {name: viable}               # planner: the name, where it is one (controller.planner)
      - {name: viable_declared, planner: viable, declares: true}
      - {name: no_traction, planner: one_step, overrides: {controller.traction.enabled: false}}
      - {name: mine, planner: "my_package.planners:add_my_planner"}
    scenarios:                       # each: a scenario (or generator), random keys as a sweep's
      - name: carry_payload
        scenario: carry_payload
        parameters: [{key: initial_heading_deg, uniform: [0.0, 360.0]}]
        samples: 5
      - name: polygons
        generator: caster_robot      # or module:function; its arguments are `generator.NAME` keys
        parameters: [{key: generator.vertices, choice: [3, 4, 5, 6, 7, 8]}]
        samples: 5
    faults:                          # each: a name, drawn simulation.faults keys, what is declared
      - {name: none}
      - name: floor
        parameters: [{key: simulation.faults.friction, values: [0.5]}]
        declared: {controller.traction.friction: 0.5}

Every planner runs every draw of every scenario under every fault class, in contact mode, with
the same draws and the same `simulation.seed` (the draw's number), so that the planners meet
exactly the same robots, paths and faults. A fault class's keys lie under `simulation.faults`
and are drawn (`uniform`, `choice`, or `values` of one value); its `declared` overrides are set
for the planners that declare (`declares: true`), after their own overrides. A generator is a
function `generator(directory, **arguments)` that writes what it needs into `directory` and
returns a Scenario; `caster_robot(directory, vertices)` is bundled (the reference robot on
`robots.synthetic.caster_polygon`). Every run is checked before any starts.
"""

import dataclasses
import itertools
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from stc_drake.config.checks import check_scenario_values
from stc_drake.config.functions import import_function
from stc_drake.config.loading import load_scenario
from stc_drake.config.planner import PLANNER_NAMES
from stc_drake.config.scenario import Scenario
from stc_drake.errors import ScenarioError, SweepError
from stc_drake.tools.sweep_spec import override_text, parse_parameter, read_spec, scenario_digest, scenario_text

SPEC_KEYS = ("seed", "planners", "scenarios", "faults")
PLANNER_KEYS = ("name", "planner", "overrides", "declares")
SCENARIO_KEYS = ("name", "scenario", "generator", "parameters", "samples")
FAULT_KEYS = ("name", "parameters", "declared")
FAULT_PREFIX = "simulation.faults."
GENERATOR_PREFIX = "generator."
RANGE_BASE = "paper_sim2"  # the scenario a fault class's ranges are checked on, where no family names one
BUNDLED_GENERATORS = {"caster_robot": "stc_drake.tools.benchmark_scenarios:caster_robot"}


@dataclass(frozen=True)
class PlannerEntry:
    """A planner of the benchmark.

    Attributes:
        name: What the tables call it.
        planner: Its `controller.planner`.
        overrides: Scenario keys it sets (its declared uncertainty, its switches).
        declares: Whether it is told each fault class's `declared` keys.
    """

    name: str
    planner: str
    overrides: dict = field(default_factory=dict)
    declares: bool = False


@dataclass(frozen=True)
class ScenarioFamily:
    """A scenario family: a scenario (or a generator of one) and its drawn keys.

    Attributes:
        name: What the tables call it.
        source: The scenario: a file, a bundled name or FILE:NAME; None for a generator.
        generator: `module:function` (or a bundled name) of a generator; None for a scenario.
        parameters: The Parameters, `generator.NAME` ones the generator's arguments.
        samples: Draws per grid point.
    """

    name: str
    source: str | None
    generator: str | None
    parameters: tuple
    samples: int


@dataclass(frozen=True)
class FaultClass:
    """A class of faults: drawn `simulation.faults` keys, and what a declaring planner is told.

    Attributes:
        name: What the tables call it.
        parameters: The drawn Parameters.
        declared: The overrides a planner that declares sets.
    """

    name: str
    parameters: tuple = ()
    declared: dict = field(default_factory=dict)


@dataclass(frozen=True)
class BenchmarkSpec:
    """A benchmark spec, as `load_benchmark_spec` reads it.

    Attributes:
        seed: The seed of every draw.
        planners: The PlannerEntries.
        scenarios: The ScenarioFamilies.
        faults: The FaultClasses.
    """

    seed: int
    planners: tuple
    scenarios: tuple
    faults: tuple


@dataclass(frozen=True)
class BenchmarkRun:
    """One run of a benchmark.

    Attributes:
        planner: Its planner's name.
        scenario: Its scenario family's name.
        fault: Its fault class's name.
        draw: Its draw's number in the family and fault class, also its `simulation.seed`.
        values: The drawn keys' values.
        scenario_config: Its Scenario.
        digest: The Scenario's hash.
    """

    planner: str
    scenario: str
    fault: str
    draw: int
    values: dict
    scenario_config: Scenario
    digest: str

    def scenario_text(self) -> str:
        """The whole scenario as text (`sweep_spec.scenario_text`)."""
        return scenario_text(self.scenario_config)


def load_benchmark_spec(path: str | Path) -> BenchmarkSpec:
    """The BenchmarkSpec of a YAML file, or of a bundled one by name (`benchmark_smoke`).

    Raises:
        SweepError: Naming what is wrong.
    """
    path, data = read_spec(path, "benchmark")
    return parse_benchmark_spec(data, str(path))


def parse_benchmark_spec(data, where: str = "benchmark spec") -> BenchmarkSpec:
    """The BenchmarkSpec of a spec's YAML data.

    Raises:
        SweepError: Naming what is wrong.
    """
    if not isinstance(data, dict) or not data:
        raise SweepError(f"{where}: empty; expected a mapping with {', '.join(SPEC_KEYS)}")
    _known_keys(data, SPEC_KEYS, where)
    seed = data.get("seed", 0)
    if not (isinstance(seed, int) and not isinstance(seed, bool)):
        raise SweepError(f"{where}: 'seed' must be a whole number, got {seed!r}")
    lists = {}
    for key in ("planners", "scenarios", "faults"):
        entries = data.get(key)
        if not isinstance(entries, list) or not entries:
            raise SweepError(f"{where}: '{key}' must be a non-empty list")
        lists[key] = entries
    planners = tuple(_planner(entry, f"{where}: planners[{i}]") for i, entry in enumerate(lists["planners"]))
    scenarios = tuple(_family(entry, f"{where}: scenarios[{i}]") for i, entry in enumerate(lists["scenarios"]))
    faults = tuple(_fault(entry, f"{where}: faults[{i}]") for i, entry in enumerate(lists["faults"]))
    for kind, entries in (("planners", planners), ("scenarios", scenarios), ("faults", faults)):
        names = [entry.name for entry in entries]
        if len(set(names)) != len(names):
            raise SweepError(f"{where}: two {kind} share a name in {names}")
    return BenchmarkSpec(seed, planners, scenarios, faults)


def _known_keys(entry, keys, where):
    unknown = [key for key in entry if key not in keys]
    if unknown:
        raise SweepError(f"{where}: unknown key '{unknown[0]}'; the keys are {', '.join(keys)}")


def _name(entry, where):
    if not isinstance(entry, dict):
        raise SweepError(f"{where}: expected a mapping with a 'name'")
    name = entry.get("name")
    if not (isinstance(name, str) and name and name.replace("_", "").replace("-", "").isalnum()):
        raise SweepError(f"{where}: 'name' must be a word (letters, digits, _ and -), got {name!r}")
    return name


def _overrides(value, where, key):
    if value is None:
        return {}
    if not (isinstance(value, dict) and all(isinstance(k, str) for k in value)):
        raise SweepError(f"{where}: '{key}' must map scenario keys to values")
    return dict(value)


def _planner(entry, where):
    name = _name(entry, where)
    _known_keys(entry, PLANNER_KEYS, f"{where} ({name})")
    planner = entry.get("planner", name)
    if not isinstance(planner, str) or (planner not in PLANNER_NAMES and ":" not in planner):
        raise SweepError(f"{where} ({name}): unknown planner {planner!r}; the planners are "
                         f"{', '.join(PLANNER_NAMES)}, or 'module:function' for one of your own")
    declares = entry.get("declares", False)
    if not isinstance(declares, bool):
        raise SweepError(f"{where} ({name}): 'declares' must be true or false, got {declares!r}")
    overrides = _overrides(entry.get("overrides"), f"{where} ({name})", "overrides")
    if "controller.planner" in overrides:
        raise SweepError(f"{where} ({name}): give the planner as 'planner', not as an override")
    return PlannerEntry(name, planner, overrides, declares)


def _parameters(entry, where):
    entries = entry.get("parameters", [])
    if not isinstance(entries, list):
        raise SweepError(f"{where}: 'parameters' must be a list of {{key, values | linspace | uniform | choice}}")
    parameters = tuple(parse_parameter(item, f"{where}: parameters[{i}]") for i, item in enumerate(entries))
    keys = [parameter.key for parameter in parameters]
    if len(set(keys)) != len(keys):
        raise SweepError(f"{where}: a key is varied twice in {keys}")
    return parameters


def _family(entry, where):
    name = _name(entry, where)
    where = f"{where} ({name})"
    _known_keys(entry, SCENARIO_KEYS, where)
    source, generator = entry.get("scenario"), entry.get("generator")
    if (source is None) == (generator is None):
        raise SweepError(f"{where}: give one of 'scenario' (a scenario) and 'generator' (module:function)")
    for value, key in ((source, "scenario"), (generator, "generator")):
        if value is not None and not isinstance(value, str):
            raise SweepError(f"{where}: '{key}' must be text, got {value!r}")
    parameters = _parameters(entry, where)
    for parameter in parameters:
        if parameter.key.startswith(GENERATOR_PREFIX) and generator is None:
            raise SweepError(f"{where}: {parameter.key} is a generator's argument, and the family has no generator")
    samples = entry.get("samples", 1)
    if not (isinstance(samples, int) and not isinstance(samples, bool) and samples >= 1):
        raise SweepError(f"{where}: 'samples' must be a whole number ≥ 1, got {samples!r}")
    return ScenarioFamily(name, source, generator, parameters, samples)


def _fault(entry, where):
    name = _name(entry, where)
    where = f"{where} ({name})"
    _known_keys(entry, FAULT_KEYS, where)
    parameters = _parameters(entry, where)
    for parameter in parameters:
        if not parameter.key.startswith(FAULT_PREFIX):
            raise SweepError(f"{where}: {parameter.key} is no fault; a fault class draws simulation.faults keys")
        if not parameter.random and len(parameter.values) != 1:
            raise SweepError(f"{where}: {parameter.key}: a fault class draws its values; give 'uniform', "
                             "'choice' or one value")
    return FaultClass(name, parameters, _overrides(entry.get("declared"), where, "declared"))


def generator_function(name: str):
    """The generator that `name` (bundled, or `module:function`) names.

    Raises:
        SweepError: If it cannot be imported.
    """
    try:
        return import_function(BUNDLED_GENERATORS.get(name, name))
    except ValueError as error:
        raise SweepError(f"generator '{name}': {error}; the bundled generators are "
                         f"{', '.join(BUNDLED_GENERATORS)}") from None


def expand_benchmark(spec: BenchmarkSpec, directory: Path) -> list[BenchmarkRun]:
    """Every run of the spec, checked, in the order planner-innermost (module docstring).

    Args:
        spec: The BenchmarkSpec.
        directory: Where generators write what they make (models, scenarios).

    Returns:
        The BenchmarkRuns.

    Raises:
        SweepError: Naming the first bad entry, key or value.
    """
    directory.mkdir(parents=True, exist_ok=True)
    for fault in spec.faults:
        _check_fault_ranges(fault, next((family.source for family in spec.scenarios if family.source), RANGE_BASE))
    runs = []
    for (f, family), (c, fault) in itertools.product(enumerate(spec.scenarios), enumerate(spec.faults)):
        rng = np.random.default_rng([spec.seed, f, c])
        grid = [p for p in family.parameters if not p.random]
        for draw, point in enumerate(itertools.product(*(p.values for p in grid)) if grid else [()]):
            for sample in range(family.samples):
                number = draw * family.samples + sample
                values = dict(zip((p.key for p in grid), point))
                values.update({p.key: p.draw(rng) for p in family.parameters if p.random})
                values.update({p.key: p.draw(rng) if p.random else p.values[0] for p in fault.parameters})
                source = _source(family, values, directory)
                base = load_scenario(source)
                scenario_values = {key: value for key, value in values.items()
                                   if not key.startswith(GENERATOR_PREFIX)}
                scenario_values = {"simulation.mode": "contact", "simulation.seed": number, **scenario_values}
                for planner in spec.planners:
                    keys = {**scenario_values, "controller.planner": planner.planner, **planner.overrides,
                            **(fault.declared if planner.declares else {})}
                    what = f"{planner.name} on {family.name} under {fault.name}"
                    scenario = _scenario(source, keys, what, base)
                    if scenario.simulation.mode != "contact":
                        raise SweepError(f"{what}: simulation.mode is '{scenario.simulation.mode}'; the benchmark "
                                         "runs on contact physics")
                    runs.append(BenchmarkRun(planner.name, family.name, fault.name, number, values, scenario,
                                             scenario_digest(scenario)))
    return runs


def _source(family, values, directory):
    """The scenario file of one draw of a family: its own, or what its generator writes."""
    if family.generator is None:
        return family.source
    arguments = {key[len(GENERATOR_PREFIX):]: value for key, value in values.items()
                 if key.startswith(GENERATOR_PREFIX)}
    try:
        scenario = generator_function(family.generator)(directory, **arguments)
    except SweepError:
        raise
    except Exception as error:  # a generator's own error, named
        raise SweepError(f"generator '{family.generator}' with {arguments}: {type(error).__name__}: {error}") from None
    if not isinstance(scenario, Scenario):
        raise SweepError(f"generator '{family.generator}' returned {type(scenario).__name__}, not a Scenario")
    text = json.dumps(_differences(dataclasses.asdict(scenario), dataclasses.asdict(Scenario())), sort_keys=True)
    path = directory / f"{family.name}-{scenario_digest(scenario)}.yaml"
    if not path.is_file():
        path.write_text(text + "\n", encoding="utf-8")
    return str(path)


def _differences(values: dict, defaults: dict) -> dict:
    """The entries of a scenario's `values` (as `dataclasses.asdict` gives them) that differ from
    the defaults', section by section: the scenario file that loads back as it."""
    differences = {}
    for key, value in values.items():
        if isinstance(value, dict) and isinstance(defaults.get(key), dict):
            inner = _differences(value, defaults[key])
            if inner:
                differences[key] = inner
        elif value != defaults.get(key):
            differences[key] = value
    return differences


def _scenario(source, values, what, base=None):
    """The checked Scenario of `source` with `values` set (`base`: the source's, if loaded already)."""
    base = base or load_scenario(source)
    lists = {}
    try:
        overrides = [override_text(base, key, value, lists) for key, value in values.items()]
        scenario = load_scenario(source, overrides=overrides)
        check_scenario_values(scenario)
    except (ScenarioError, ValueError) as error:
        raise SweepError(f"{what}: {error}") from None
    return scenario


def _check_fault_ranges(fault: FaultClass, source: str) -> None:
    """Raises SweepError where an end of a fault class's range (or a value it draws) lies
    outside its field, on the scenario `source`: each end with the class's other keys at their
    first ends."""
    ends = {parameter.key: (parameter.bounds if parameter.bounds is not None
                            else parameter.choices if parameter.choices is not None else parameter.values)
            for parameter in fault.parameters}
    first = {key: values[0] for key, values in ends.items()}
    for key, values in ends.items():
        for end in values:
            _scenario(source, {"simulation.mode": "contact", **first, key: end},
                      f"fault class {fault.name}: {key} = {end!r} lies outside its field")
