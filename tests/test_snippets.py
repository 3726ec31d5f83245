"""The README's code blocks run as they stand, and do what they print: the planner in a diagram
of one's own, without contact physics and on it."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def python_blocks(path):
    """The ```python blocks of a markdown file, in order."""
    return re.findall(r"```python\n(.*?)```", path.read_text(encoding="utf-8"), flags=re.DOTALL)


def test_the_readme_has_a_snippet_for_each_mode():
    blocks = python_blocks(README)
    assert len(blocks) == 2
    assert "add_kinematic_robot" in blocks[0] and "add_contact_robot" in blocks[1]


@pytest.mark.slow
@pytest.mark.parametrize("count, figure", [(1, r"least margin (\d+\.\d) mm"), (2, r"least normal force (\d+\.\d) N")])
def test_the_readme_s_snippets_run_and_keep_the_robot_up(count, figure, tmp_path):
    """The first block alone, then both (the second continues from the first), each in a fresh
    interpreter: the kinematic run keeps the ZMP inside, the contact one every support loaded."""
    script = tmp_path / "snippet.py"
    script.write_text("\n".join(python_blocks(README)[:count]), encoding="utf-8")
    run = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    values = [float(value) for value in re.findall(figure, run.stdout)]
    assert values and values[-1] > 0.0  # mm inside the polygon, or N on the least loaded support
