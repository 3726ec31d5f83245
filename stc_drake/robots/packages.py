"""Where `package://NAME/...` URLs point: stc_drake's own models, the folders a scenario
names, ROS_PACKAGE_PATH, and robot packages installed from PyPI.

A Python distribution such as `example-robot-data` installs its robots under a
folder named after the package, `.../share/example-robot-data/package.xml`;
that folder is found through the distribution's file list.
"""

import importlib.metadata
import importlib.util
import os
import re
from pathlib import Path

from pydrake.multibody.parsing import PackageMap

from stc_drake.config.data_files import PACKAGE_NAME, package_data_directory

# Packages an extra of stc-drake installs: the message names the extra.
EXTRAS = {"example-robot-data": "robots"}
URL_PACKAGE = re.compile(r"package://([^/]+)/")


def models_directory() -> Path:
    """The folder holding `package.xml` and the robot files.

    Returns:
        The folder.
    """
    return package_data_directory("models", "models")


def register_packages(package_map: PackageMap, packages: dict[str, str] | None = None) -> None:
    """Adds stc_drake's models, the `packages` and ROS_PACKAGE_PATH to a parser's package map.

    Args:
        package_map: The parser's package map.
        packages: Package name → folder; a name already known is pointed at the new folder.

    Raises:
        ValueError: For a named folder that does not exist.
    """
    if not package_map.Contains(PACKAGE_NAME):
        package_map.AddPackageXml(str(models_directory() / "package.xml"))
    for name, folder in (packages or {}).items():
        path = Path(folder).expanduser().resolve()
        if not path.is_dir():
            raise ValueError(f"packages.{name}: '{folder}' is not a folder")
        if package_map.Contains(name):
            if Path(package_map.GetPath(name)).resolve() == path:
                continue
            package_map.Remove(name)
        package_map.Add(name, str(path))
    if os.environ.get("ROS_PACKAGE_PATH"):
        package_map.PopulateFromRosPackagePath()


def require_packages(package_map: PackageMap, text: str) -> None:
    """Makes every package that a `package://` URL in `text` names known to `package_map`.

    A package not known yet is taken from an installed Python distribution of its name.

    Args:
        package_map: The parser's package map.
        text: A URL, or a model's attribute values.

    Raises:
        ValueError: For a package not found; the message says what to do.
    """
    for name in dict.fromkeys(URL_PACKAGE.findall(text)):
        if package_map.Contains(name):
            continue
        folder = installed_package_folder(name)
        if folder is None:
            raise ValueError(missing_package_message(name))
        package_map.Add(name, str(folder))


def installed_package_folder(name: str) -> Path | None:
    """The folder of package `name` that the Python distribution of the same name installed.

    Args:
        name: The package's name.

    Returns:
        The folder holding its package.xml, or None.
    """
    try:
        distribution = importlib.metadata.distribution(name)
    except importlib.metadata.PackageNotFoundError:
        return None
    for file in distribution.files or ():
        if file.name == "package.xml" and len(file.parts) >= 2 and file.parts[-2] == name:
            return Path(distribution.locate_file(file)).resolve().parent
    return None


def missing_package_message(name: str) -> str:
    """What to do about a package that no folder provides.

    Args:
        name: The package's name.

    Returns:
        The message.
    """
    if name in EXTRAS:
        return f"the package '{name}' is not installed: pip install 'stc-drake[{EXTRAS[name]}]'"
    return (f"the package '{name}' is not known: name its folder in the scenario "
            f"(packages: {{{name}: /path/to/{name}}}), install it with pip, or add it to ROS_PACKAGE_PATH")
