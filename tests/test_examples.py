"""The README's example of composing the systems into one's own diagram."""

import importlib.util
from pathlib import Path

import numpy as np

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "compose_your_own_diagram.py"


def test_composed_diagram_keeps_the_zmp_inside():
    spec = importlib.util.spec_from_file_location("compose_your_own_diagram", EXAMPLE)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    margin = example.main()
    assert margin.size == 201
    assert np.all(margin > 0)
