"""The installed package is the source tree: every subpackage is listed for setuptools."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def listed_packages():
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    block = re.search(r"^packages = \[(.*?)\]", text, re.S | re.M).group(1)
    return set(re.findall(r'"([\w.]+)"', block))


def test_every_subpackage_of_stc_drake_is_installed():
    """`pip install .` installs only the listed packages: a subpackage left out imports in the
    work tree and fails in an installed copy."""
    source = ROOT / "stc_drake"
    packages = {".".join(("stc_drake",) + path.parent.relative_to(source).parts)
                for path in source.rglob("__init__.py")}
    assert packages - listed_packages() == set(), "add these to [tool.setuptools] packages in pyproject.toml"


def test_the_package_list_is_read():
    assert {"stc_drake", "stc_drake.planning", "stc_drake.models"} <= listed_packages()
