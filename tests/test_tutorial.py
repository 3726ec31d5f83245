"""The tutorial notebook, examples/tutorial.ipynb: it runs from top to bottom, and it is
stored clean (no outputs, no execution counts) so that its diffs show only what was written."""

import json
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
NOTEBOOK = EXAMPLES / "tutorial.ipynb"
CELL_TIMEOUT = 600  # s, for any one cell


def test_tutorial_is_stored_without_outputs_or_execution_counts():
    notebook = json.loads(NOTEBOOK.read_text(encoding="utf-8"))
    assert notebook["metadata"]["kernelspec"]["name"] == "python3"
    code_cells = [(index, cell) for index, cell in enumerate(notebook["cells"]) if cell["cell_type"] == "code"]
    assert code_cells
    for index, cell in code_cells:
        assert cell.get("outputs") == [], f"cell {index} has stored outputs"
        assert cell.get("execution_count") is None, f"cell {index} has an execution count"


def test_tutorial_imports_only_the_public_api():
    notebook = json.loads(NOTEBOOK.read_text(encoding="utf-8"))
    source = "\n".join("".join(cell["source"]) for cell in notebook["cells"] if cell["cell_type"] == "code")
    assert "from stc_drake import" in source
    assert "stc_drake." not in source.replace("from stc_drake import", ""), "imports from a stc_drake submodule"


@pytest.mark.slow
def test_tutorial_runs_without_errors():
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(
        notebook, timeout=CELL_TIMEOUT, kernel_name="python3", resources={"metadata": {"path": str(EXAMPLES)}})
    client.execute()  # raises CellExecutionError, with the cell's traceback, if any cell raises
    errors = [output for cell in notebook.cells if cell.cell_type == "code"
              for output in cell.outputs if output.output_type == "error"]
    assert not errors
