"""Where stc-drake's own data lives: the reference robot's package and the bundled scenarios."""

import importlib.util
from pathlib import Path

PACKAGE_NAME = "stc_drake"


REFERENCE_ROBOT_URL = f"package://{PACKAGE_NAME}/stc_robot.urdf"


def package_data_directory(subpackage: str, source_folder: str) -> Path:
    """Where the installed `stc_drake.<subpackage>` data lives, else `source_folder` of a checkout.

    Args:
        subpackage: The data's subpackage of stc_drake, e.g. `models`.
        source_folder: Its folder at the root of a source checkout, e.g. `diagrams`.

    Returns:
        The folder.
    """
    spec = importlib.util.find_spec(f"stc_drake.{subpackage}")
    if spec is not None and spec.submodule_search_locations:
        return Path(list(spec.submodule_search_locations)[0])
    return Path(__file__).resolve().parents[2] / source_folder
