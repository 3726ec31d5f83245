"""The code blocks of the composing page run as they stand, and do what they print."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

COMPOSING = Path(__file__).resolve().parents[1] / "docs" / "composing.md"


def python_blocks(path):
    """The ```python blocks of a markdown file, in order."""
    return re.findall(r"```python\n(.*?)```", path.read_text(encoding="utf-8"), flags=re.DOTALL)


def test_the_composing_page_has_a_snippet_for_each_mode():
    blocks = python_blocks(COMPOSING)
    assert len(blocks) == 2
    assert "add_kinematic_robot" in blocks[0] and "add_contact_robot" in blocks[1]


@pytest.mark.slow
@pytest.mark.parametrize("index, figure", [(0, r"least margin (\d+\.\d) mm"), (1, r"least normal force (\d+\.\d) N")])
def test_a_composing_snippet_runs_and_keeps_the_robot_up(index, figure, tmp_path):
    """Each block in a fresh interpreter: the kinematic one keeps the ZMP inside, the contact one
    every support loaded."""
    script = tmp_path / "snippet.py"
    script.write_text(python_blocks(COMPOSING)[index], encoding="utf-8")
    run = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    value = float(re.search(figure, run.stdout).group(1))
    assert value > 0.0  # mm inside the polygon, or N on the least loaded support
