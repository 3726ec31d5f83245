"""The examples use the public API only: the names of `stc_drake.__all__`, imported from the
package, and the modules docs/api.md documents whole (`.. automodule::`). Parsed with `ast`, so
no example runs."""

import ast
import importlib
import re
from pathlib import Path

import pytest

import stc_drake

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))
PUBLIC_MODULES = set(re.findall(r"^\.\. automodule:: (stc_drake(?:\.\w+)+)\s*$",
                                (ROOT / "docs" / "api.md").read_text(encoding="utf-8"), re.M))


def public_names(module_name):
    """The public names of a public module: its `__all__`, or its names without a leading _."""
    module = importlib.import_module(module_name)
    return set(getattr(module, "__all__", None) or (name for name in vars(module) if not name.startswith("_")))


def private_uses(text):
    """What a file's text imports or reaches of stc_drake beyond the public API: a line each."""
    found, inner = [], set()
    for node in ast.walk(ast.parse(text)):  # breadth first: an attribute chain's outermost node first
        if isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "stc_drake":
            for alias in node.names:
                dotted = f"{node.module}.{alias.name}"
                if node.module == "stc_drake":
                    public = alias.name in stc_drake.__all__ or dotted in PUBLIC_MODULES
                else:
                    public = dotted in PUBLIC_MODULES or (node.module in PUBLIC_MODULES
                                                          and alias.name in public_names(node.module))
                if not public:
                    found.append(f"line {node.lineno}: from {node.module} import {alias.name}")
        elif isinstance(node, ast.Import):
            found += [f"line {node.lineno}: import {alias.name}" for alias in node.names
                      if alias.name.split(".")[0] == "stc_drake" and alias.name != "stc_drake"
                      and alias.name not in PUBLIC_MODULES]
        elif isinstance(node, ast.Attribute) and id(node) not in inner and _dotted(node).startswith("stc_drake."):
            dotted, part = _dotted(node), node.value
            while isinstance(part, ast.Attribute):
                inner.add(id(part))
                part = part.value
            first = dotted.split(".")[1]
            if first not in stc_drake.__all__ and not any(dotted == module or dotted.startswith(module + ".")
                                                          or module.startswith(dotted + ".")
                                                          for module in PUBLIC_MODULES):
                found.append(f"line {node.lineno}: {dotted}")
    return found


def _dotted(node):
    """The dotted name of an attribute chain on a name (`stc_drake.tools.report`), else ''."""
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    return ".".join([node.id, *reversed(parts)]) if isinstance(node, ast.Name) else ""


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda path: path.name)
def test_every_example_uses_the_public_api_only(path):
    found = private_uses(path.read_text(encoding="utf-8"))
    assert not found, f"examples/{path.name} uses names outside the public API (docs/api.md): {found}"


def test_the_public_modules_are_modules_of_the_package():
    assert PUBLIC_MODULES and all(importlib.import_module(name) for name in PUBLIC_MODULES)


def test_the_check_finds_a_name_from_inside_the_package():
    """The check itself can fail: a module's own name, a public module's private one, a
    module reached by its attributes."""
    text = ("import stc_drake\nfrom stc_drake import load_scenario, simulate\n"
            "from stc_drake.config.loading import bundled_scenarios_directory\n"
            "from stc_drake.tools.plotting import _panels, run_figure\n"
            "from stc_drake.tools import report\nprint(stc_drake.tools.report.comparison_table)\n")
    assert private_uses(text) == [
        "line 3: from stc_drake.config.loading import bundled_scenarios_directory",
        "line 4: from stc_drake.tools.plotting import _panels",
        "line 5: from stc_drake.tools import report",
        "line 6: stc_drake.tools.report.comparison_table",
    ]
