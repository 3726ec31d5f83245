"""The figures the documentation quotes of a run, by name, in the units the pages quote them in.

`stc_drake.tools.doc_figures` reads a page's markers, which name these metrics, and compares
the numbers beside them with what `metric_value` gives for the run. A metric takes the run's
SimulationResult and, where its name has one, an argument: a support, p1 … pn in the
polygon's order (clockwise from the right wheel), as in `first_lift[p3]`, or a family of the
planner's rows, as in `binding_periods[joint_limits]`.

A value is a float or an int (a count), a list of floats, a bool (quoted yes / no) or None
(quoted never).
"""

import numpy as np

from stc_drake.planning.stc_qp import ControllerStatus
from stc_drake.simulation.contact import LOADED_FORCE
from stc_drake.simulation.run import wrapped_degrees

MM = 1e3  # mm per m
MM_S = 1e3  # mm/s per m/s
PEAK_WINDOW = (5.0, 6.0)  # s: the paper's window of the wheels' rate, Fig. 3(a) against 4(a)


def _periods(result, status):
    return int(result.periods_by_status[status])


def _status_times(result, status):
    return result.t[result.status == status]


def _first(times):
    return float(times[0]) if times.size else None


def _last(times):
    return float(times[-1]) if times.size else None


def _peak_wheel_rate_in_window(result):
    window = (result.t >= PEAK_WINDOW[0]) & (result.t <= PEAK_WINDOW[1])
    return float(np.max(np.abs(result.velocity_command[window, :2])))


def _excursion(result, index):
    excursion = result.excursions()
    return None if excursion is None else excursion[index]


def _unloaded(result):
    """Per support, whether it ever carried under 1 N."""
    return np.min(result.normal_forces, axis=0) < LOADED_FORCE


def _support(argument, result):
    """The index of support `pN` (1-based in the name) in the polygon's order."""
    if not argument or argument[0] != "p" or not argument[1:].isdigit():
        raise ValueError(f"a support is named p1 … pn, not '{argument}'")
    index = int(argument[1:]) - 1
    if not 0 <= index < result.normal_forces.shape[1]:
        raise ValueError(f"support {argument}: the polygon has {result.normal_forces.shape[1]} supports")
    return index


def _first_lift(result, argument):
    unloaded = result.normal_forces[:, _support(argument, result)] < LOADED_FORCE
    return _first(result.t[unloaded])


def _lifted_time(result, argument):
    """How long in all (s) the support carried under 1 N (`SimulationResult.time_where`)."""
    return result.time_where(result.normal_forces[:, _support(argument, result)] < LOADED_FORCE)


# Metrics of any run: (what it is, its unit, the function of the SimulationResult).
KINEMATIC = {
    "max_u": ("the largest stability twist", "N·m", lambda r: float(np.max(r.stability_twists))),
    "min_margin": ("the ZMP's least margin", "mm", lambda r: MM * float(np.min(r.margin))),
    "mean_margin": ("the ZMP's mean margin", "mm", lambda r: MM * float(np.mean(r.margin))),
    "initial_margin": ("the ZMP's margin at the start", "mm", lambda r: MM * float(r.margin[0])),
    "initial_zmp_offset": ("how far the ZMP starts off the trunk's x axis", "mm",
                           lambda r: MM * abs(float(r.zmp[0, 1]))),
    "max_tracking_error": ("the largest tracking error", "mm", lambda r: MM * float(np.max(r.tracking_error()))),
    "final_tracking_error": ("the tracking error at the end", "mm", lambda r: MM * float(r.tracking_error()[-1])),
    "peak_wheel_speed": ("the wheels' peak rate", "rad/s",
                         lambda r: float(np.max(np.abs(r.velocity_command[:, :2])))),
    "peak_wheel_speed_time": ("when the wheels peak", "s",
                              lambda r: float(r.t[np.argmax(np.max(np.abs(r.velocity_command[:, :2]), axis=1))])),
    "peak_wheel_speed_5_to_6_s": ("the wheels' peak rate between 5 and 6 s", "rad/s", _peak_wheel_rate_in_window),
    "final_heading": ("the heading at the end, in (−180°, 180°]", "deg",
                      lambda r: wrapped_degrees(float(np.degrees(r.configuration[-1, 2])))),
    "final_heading_unwrapped": ("the heading at the end, as turned from the start", "deg",
                                lambda r: float(np.degrees(r.configuration[-1, 2]))),
    "heading_turned": ("how far the heading turned, start to end", "deg",
                       lambda r: float(np.degrees(abs(r.configuration[-1, 2] - r.configuration[0, 2])))),
    "initial_static_margin": ("the centre of mass's margin at the start", "mm",
                              lambda r: MM * float(r.static_margin[0])),
    "final_static_margin": ("the centre of mass's margin at the end", "mm", lambda r: MM * float(r.static_margin[-1])),
    "control_periods": ("control periods", "", lambda r: int(np.sum(r.periods_by_status))),
    "relaxed_periods": ("TASK_RELAXED periods", "", lambda r: _periods(r, ControllerStatus.TASK_RELAXED)),
    "safe_stop_periods": ("SAFE_STOP periods", "", lambda r: _periods(r, ControllerStatus.SAFE_STOP)),
    "first_relaxed": ("the first TASK_RELAXED sample", "s",
                      lambda r: _first(_status_times(r, ControllerStatus.TASK_RELAXED))),
    "first_safe_stop": ("the first SAFE_STOP sample", "s",
                        lambda r: _first(_status_times(r, ControllerStatus.SAFE_STOP))),
    "last_safe_stop": ("the last SAFE_STOP sample", "s", lambda r: _last(_status_times(r, ControllerStatus.SAFE_STOP))),
    "zmp_leaves": ("when the ZMP first left the polygon", "s", lambda r: _excursion(r, 0)),
    "zmp_outside_time": ("how long the ZMP lay outside", "s", lambda r: _excursion(r, 1)),
    "zmp_outside_depth": ("how far outside the ZMP went", "mm",
                          lambda r: None if r.excursions() is None else MM * r.excursions()[2]),
    "min_clearance": ("the least obstacle clearance", "mm", lambda r: MM * float(np.min(r.clearance))),
}

# Metrics of a contact run.
CONTACT = {
    "least_normal_forces": ("each support's least normal force", "N",
                            lambda r: np.min(r.normal_forces, axis=0).tolist()),
    "least_normal_force": ("the least normal force on any support", "N", lambda r: float(np.min(r.normal_forces))),
    "lift_off": ("when a support first carried under 1 N, but at the start alone", "s", lambda r: r.lift_off_time()),
    "max_tilt": ("the trunk's largest tilt", "deg", lambda r: float(np.degrees(np.max(r.tilt)))),
    "final_tilt": ("the trunk's tilt at the end", "deg", lambda r: float(np.degrees(r.tilt[-1]))),
    "tipped": ("whether it fell", "", lambda r: bool(r.tipped)),
    "centre_of_pressure_rms": ("the centre of pressure's RMS distance from the ZMP", "mm",
                               lambda r: MM * r.centre_of_pressure_error()),
    "max_wheel_slip": ("the wheels' largest slip", "mm/s", lambda r: MM_S * float(np.max(r.wheel_slip))),
    "saturated_samples": ("samples with an actuator saturated", "", lambda r: int(np.count_nonzero(r.saturated()))),
    "support_lifts": ("times a support carried under 1 N for over a period", "", lambda r: len(r.support_lifts())),
    "unloaded_supports": ("supports that carried under 1 N at some sample", "", lambda r: int(np.sum(_unloaded(r)))),
    "support_count": ("supports", "", lambda r: int(r.normal_forces.shape[1])),
}

# Metrics of one support of a contact run, `name[pN]`.
PER_SUPPORT = {
    "least_normal_force_of": ("the support's least normal force", "N",
                              lambda r, p: float(np.min(r.normal_forces[:, _support(p, r)]))),
    "first_lift": ("when the support first carried under 1 N", "s", _first_lift),
    "lifted_time": ("how long in all the support carried under 1 N", "s", _lifted_time),
}


def _binding_periods(result, family):
    """The control periods whose command met a row of the family with equality."""
    families = list(result.binding_families or ())
    if family not in families:
        raise ValueError(f"the run's planner has no rows '{family}': it has {', '.join(families)}")
    return int(result.periods_by_binding[families.index(family)])


# Metrics of one row family of any run, `name[family]`.
PER_FAMILY = {
    "binding_periods": ("periods with the family's rows binding", "", _binding_periods),
}


def metric_names() -> list[str]:
    """Every metric's name, the per-support ones with `[p…]`, the per-family ones with `[family]`."""
    return (sorted(KINEMATIC) + sorted(CONTACT) + sorted(f"{name}[p…]" for name in PER_SUPPORT)
            + sorted(f"{name}[family]" for name in PER_FAMILY))


def split_metric(name: str) -> tuple[str, str | None]:
    """(the metric's name, its argument or None) of `name` or `name[argument]`.

    Raises:
        ValueError: For an unknown metric, or an argument given to one without, or none to one with.
    """
    base, _, rest = name.partition("[")
    argument = rest.removesuffix("]") if rest else None
    if base in KINEMATIC or base in CONTACT:
        if argument is not None:
            raise ValueError(f"metric '{base}' takes no argument")
    elif base in PER_SUPPORT or base in PER_FAMILY:
        if argument is None:
            raise ValueError(f"metric '{base}' takes an argument: {base}[{'p1' if base in PER_SUPPORT else 'zmp'}]")
    else:
        raise ValueError(f"unknown metric '{name}'; the metrics are {', '.join(metric_names())}")
    return base, argument


def needs_contact(name: str) -> bool:
    """Whether the metric exists only for a contact run."""
    base, _ = split_metric(name)
    return base in CONTACT or base in PER_SUPPORT


def metric_value(name: str, result):
    """The metric `name` of a run, in the unit the pages quote it in.

    Args:
        name: A metric's name, `name[argument]` for a per-support one.
        result: The run's SimulationResult.

    Returns:
        Its value: a float, an int, a list of floats, a bool, or None (never).

    Raises:
        ValueError: For an unknown metric, or a contact one of a kinematic run.
    """
    base, argument = split_metric(name)
    if needs_contact(name) and not result.contact:
        raise ValueError(f"metric '{name}' is of a contact run: add --contact to the run")
    if base in PER_SUPPORT or base in PER_FAMILY:
        return (PER_SUPPORT.get(base) or PER_FAMILY[base])[2](result, argument)
    return (KINEMATIC.get(base) or CONTACT[base])[2](result)
