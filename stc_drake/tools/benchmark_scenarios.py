"""The benchmark's bundled scenario generators (`benchmark_spec`): a generator writes what its
scenario needs into a folder and returns the Scenario."""

from pathlib import Path

from stc_drake.config.scenario import Scenario
from stc_drake.robots.synthetic import caster_robot_urdf

PAPER_ARM_DEG = [60.0, -30.0, -100.0]  # simulation 2's start


def caster_robot(directory: Path, vertices: int = 3) -> Scenario:
    """The reference robot on a support polygon of `vertices` (its wheels and vertices − 2 caster
    balls, `synthetic.caster_polygon`), from simulation 2's start; 3 is the reference robot.

    Args:
        directory: Where the model file goes.
        vertices: The polygon's vertex count, 3 to 32.

    Returns:
        The Scenario, its model in `directory`.
    """
    if isinstance(vertices, bool) or not float(vertices).is_integer():
        raise ValueError(f"vertices must be a whole number, got {vertices!r}")
    vertices = int(vertices)
    if vertices == 3:
        return Scenario(initial_arm_deg=list(PAPER_ARM_DEG))
    path = Path(directory).resolve() / f"caster_robot_{vertices}.urdf"
    text = caster_robot_urdf(vertices)
    if not path.is_file() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")
    return Scenario(model_url=str(path), initial_arm_deg=list(PAPER_ARM_DEG))
