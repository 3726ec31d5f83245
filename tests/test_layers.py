"""The package's layers: every module imports only from its own subpackage and from the
layers below it, never from one above (parsed with `ast`, so no import runs)."""

import ast
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "stc_drake"
# Bottom to top. A module may import from its own subpackage and from any layer below.
LAYERS = ["errors", "geometry", "config", "robots", "planning", "simulation", "hardware", "tools"]
TOP = len(LAYERS)  # stc_drake/__init__.py re-exports from every layer


def layer_of(module):
    """The layer index of a module name such as `stc_drake.planning.stc_qp`."""
    parts = module.split(".")
    if parts == ["stc_drake"] or parts[1:] == ["__init__"]:
        return TOP
    if parts[1] not in LAYERS:
        raise AssertionError(f"{module} belongs to no layer; the layers are {', '.join(LAYERS)}")
    return LAYERS.index(parts[1])


def module_name(path):
    relative = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(relative.parts)
    if parts[-1] == "__init__" and len(parts) > 1:
        parts = parts[:-1]
    return ".".join(parts)


def imported_modules(path):
    """The stc_drake modules a file imports, with the line of each import."""
    tree = ast.parse(path.read_text(), str(path))
    package = module_name(path) if path.name == "__init__.py" else module_name(path).rpartition(".")[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(alias.name, node.lineno) for alias in node.names if alias.name.startswith("stc_drake")]
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # a relative import, resolved against the file's package
                base = package.split(".")[:len(package.split(".")) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            if name == "stc_drake":  # `from stc_drake import x`: x is a module or a re-exported name
                found += [(f"stc_drake.{alias.name}" if (PACKAGE / alias.name).exists()
                           or (PACKAGE / f"{alias.name}.py").exists() else "stc_drake", node.lineno)
                          for alias in node.names]
            elif name.startswith("stc_drake"):
                found.append((name, node.lineno))
    return found


MODULES = sorted(p for p in PACKAGE.rglob("*.py"))


@pytest.mark.parametrize("path", MODULES, ids=[module_name(p) for p in MODULES])
def test_imports_go_only_down(path):
    here = module_name(path)
    own = layer_of(here)
    for target, line in imported_modules(path):
        there = layer_of(target)
        assert there < own or (there == own and own != TOP and target.split(".")[1] == here.split(".")[1]), (
            f"{here}:{line} imports {target}, a layer above or beside it "
            f"({LAYERS[own] if own < TOP else 'the package'} → {LAYERS[there] if there < TOP else 'the package'})")


def test_every_module_is_in_a_layer():
    for path in MODULES:
        layer_of(module_name(path))


def test_the_layer_check_catches_an_upward_import(tmp_path):
    """The check itself can fail: an import from planning inside geometry is caught."""
    fake = PACKAGE / "geometry" / "support_polygon.py"
    tree_text = fake.read_text() + "\nfrom stc_drake.planning.stc_qp import StcQp\n"
    probe = tmp_path / "probe.py"
    probe.write_text(tree_text)
    targets = {t for t, _ in imported_modules_text(tree_text, "stc_drake.geometry")}
    assert "stc_drake.planning.stc_qp" in targets
    assert layer_of("stc_drake.planning.stc_qp") > layer_of("stc_drake.geometry.support_polygon")


def imported_modules_text(text, package):
    tree = ast.parse(text)
    return [(node.module, node.lineno) for node in ast.walk(tree)
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("stc_drake")]


# The row families sit below what assembles a period from them: they take a Linearisation and
# give RowBlocks, and know nothing of the programs, the solvers or the systems.
ROW_FAMILIES = PACKAGE / "planning" / "rows"
BELOW_THE_ROWS = ("stc_drake.errors", "stc_drake.geometry", "stc_drake.config", "stc_drake.planning.qp",
                  "stc_drake.planning.linearisation", "stc_drake.planning.ground_forces", "stc_drake.planning.pivot",
                  "stc_drake.planning.rows")


@pytest.mark.parametrize("path", sorted(ROW_FAMILIES.glob("*.py")), ids=lambda p: p.stem)
def test_the_row_families_import_nothing_that_assembles_a_period(path):
    for target, line in imported_modules(path):
        assert any(target == allowed or target.startswith(allowed + ".") for allowed in BELOW_THE_ROWS), (
            f"{module_name(path)}:{line} imports {target}: a row family imports only {', '.join(BELOW_THE_ROWS)}")


def test_the_row_families_check_catches_an_import_of_the_planner(tmp_path, monkeypatch):
    """The check itself can fail: a family that imports StcQp, or a module whose name only starts
    like an allowed one, is caught by the test above."""
    for line in ("from stc_drake.planning.stc_qp import StcQp\n", "from stc_drake.planning.qpx import X\n"):
        probe = tmp_path / "probe.py"
        probe.write_text('"""A probe."""\n' + line)
        monkeypatch.setattr(sys.modules[__name__], "module_name", lambda path: "stc_drake.planning.rows.probe")
        with pytest.raises(AssertionError, match="a row family imports only"):
            test_the_row_families_import_nothing_that_assembles_a_period(probe)
