"""The conditions under which a command leaves the robot able to stop without tipping.

Pure numpy. Everything is affine in the command v = q̇_v that the controller
holds over the next period Δt, linearised at the configuration q where the
period starts. Wrenches are support wrenches [f; τ] in the trunk frame (N, and
N·m about the trunk origin), as in `stc_drake.geometry.support_polygon`.

The backup that certifies a command is a *geometric brake*: after v, every
joint rate shrinks by the factor γ = 1 − Δt/T_b each period, a deceleration of
|v|/T_b with the time constant T_b (s). In its k-th period (k ≥ 1) the rate is
ρv with ρ = γ^k, the joints have moved by v·T_b·(1 − ρ), and the support wrench
is, with the wrench at rest S linear in the arm's displacement,

    f^S(ρ) = −ρ M_K v/T_b + S(q + v T_b (1 − ρ)) + ρ² P
           = ρ·[−M_K v/T_b + S(q) + ρP] + (1 − ρ)·S(q + v T_b)

with M_K the wrench per unit q̈_v and P the velocity products (Coriolis,
centripetal, K̇ q̇_v). Since ρP lies between 0 and P, f^S stays in the convex
hull of three wrenches: −M_K v/T_b + S(q) with and without P, and the wrench at
rest at q + v T_b. The ZMP conditions are linear in the wrench, so the whole
brake keeps them when those three do. The brake moves each joint by v·T_b in
all, and it is the same brake from every state it passes through, so a command
it certifies leaves braking certified a period later.
"""

from dataclasses import dataclass

import numpy as np

from stc_drake.planning.linearisation import FORCE_Z
from stc_drake.planning.programs import RowBlock, SlackPrice
from stc_drake.planning.pushes import PushBound

STABILITY_ROW_BLOCKS = 5  # blocks of n rows in `stability_rows`; the last is the rest configuration's


@dataclass(frozen=True)
class ViabilitySettings:
    """The settings of the viability conditions.

    Attributes:
        braking_time: T_b of the geometric brake (s).
        zmp_margin: δ, how far (m) the ZMP keeps inside every edge while moving.
        static_margin: s, how far (m) the centre of mass keeps inside every edge at rest
            (never less than δ).
        centre_of_mass_error: |Δc| (m): the rows hold for a centre of mass off by this along
            the trunk's x and y (`centre_of_mass_tightening`).
        push: The PushBound the rows hold for, or None.
    """

    braking_time: float
    zmp_margin: float
    static_margin: float
    centre_of_mass_error: float = 0.0
    push: PushBound | None = None


def centre_of_mass_tightening(wrench_rows, error, weight):
    """How much rows r·F ≤ b of a support wrench tighten for a centre of mass off by up to
    `error` (m) along the trunk's x and y: moved by Δc, the weight W adds the moment
    (Δc_y W, −Δc_x W, 0), so the worst case adds error·W·(|r_τx| + |r_τy|).

    Args:
        wrench_rows: The rows r (k × 6), on [f; τ].
        error: |Δc| (m).
        weight: W (N).

    Returns:
        The k amounts (the rows' units).
    """
    rows = np.asarray(wrench_rows)
    return error * weight * (np.abs(rows[:, 3]) + np.abs(rows[:, 4]))


def margin_twist_matrix(polygon, margin):
    """(n × 6) rows of u_i + δ·f_z: ≤ 0 exactly when the ZMP is δ or more inside edge i.

    Args:
        polygon: The SupportPolygon, with n edges.
        margin: δ (m).

    Returns:
        The rows, acting on a support wrench [f; τ] (N, N·m).
    """
    rows = np.array(polygon.twist_matrix)
    rows[:, FORCE_Z] += margin
    return rows


def stability_rows(linearisation, polygon, settings):
    """(G, h) with G v ≤ h: the ZMP conditions on this period and on the brake after it.

    Five blocks of n rows: this period's ZMP at least δ inside (the paper's
    STC, backed off) at its start and at its end, where the arm has moved by
    vΔt; the brake's two braking wrenches (module docstring),
    with and without the velocity products, δ inside; and at the brake's rest
    configuration, where the ZMP is the centre of mass, the centre of mass at
    least min(s, its distance now) inside each edge, so that a robot nearer an
    edge than s is never moved nearer (s ≥ δ).

    Args:
        linearisation: The Linearisation of this period.
        polygon: The SupportPolygon, with n edges.
        settings: The ViabilitySettings: T_b, δ and s.

    Returns:
        (G, h), STABILITY_ROW_BLOCKS·n × nv and STABILITY_ROW_BLOCKS·n, in the order above.
    """
    lin, brake = linearisation, settings.braking_time
    margin_rows = margin_twist_matrix(polygon, settings.zmp_margin)
    twist_rows = polygon.twist_matrix
    now_matrix, now_offset = lin.command_wrench()
    braking, braking_offset = lin.braking_wrench(brake)
    without_products = -lin.inertia / brake
    rest_matrix = twist_rows @ lin.static_rate * brake
    static_twists = twist_rows @ lin.static
    distances_now = -static_twists / lin.weight
    kept = np.minimum(settings.static_margin, distances_now)
    period_end = now_matrix + lin.static_rate * lin.period
    G = np.concatenate([margin_rows @ now_matrix, margin_rows @ period_end, margin_rows @ braking,
                        margin_rows @ without_products, rest_matrix])
    h = -np.concatenate([
        margin_rows @ now_offset,
        margin_rows @ now_offset,
        margin_rows @ braking_offset,
        margin_rows @ lin.static,
        static_twists + lin.weight * kept,
    ])
    if not settings.centre_of_mass_error and settings.push is None:
        return G, h  # the nominal model: nothing to tighten, nor to cap
    tightening = np.zeros_like(h)
    if settings.centre_of_mass_error:
        moving = centre_of_mass_tightening(margin_rows, settings.centre_of_mass_error, lin.weight)
        rest = centre_of_mass_tightening(twist_rows, settings.centre_of_mass_error, lin.weight)
        tightening += np.concatenate([moving] * (STABILITY_ROW_BLOCKS - 1) + [rest])
    if settings.push is not None:  # each block's rows with its point's rest time, as in G
        tightening += np.concatenate([settings.push.wrench_tightening(rows, lin, rest_time) for rows, rest_time in (
            (margin_rows, 0.0), (margin_rows, lin.period), (margin_rows, 0.0), (margin_rows, 0.0),
            (twist_rows, brake))])
    moving = slice(0, (STABILITY_ROW_BLOCKS - 1) * polygon.vertex_count)
    tightening[moving] = kept_tightening(G[moving], h[moving], tightening[moving], lin.previous)
    return G, h - tightening


def kept_tightening(G, h, tightening, previous):
    """A model error's tightening of ZMP rows G v ≤ h, capped at the room the previous command leaves.

    A robot of the declared set with less room than the worst case is then kept no worse off
    than the previous command leaves it, never below the nominal rows; the rest rows, which the
    relaxed program lets give way, lead it back into room. Without the cap a start inside the
    nominal margin but not the set's would leave no command at all.

    Args:
        G: The rows (k × nv).
        h: Their nominal bounds (k).
        tightening: The model error's worst case per row (k; ≥ 0).
        previous: The previous command (rad/s).

    Returns:
        min(tightening, max(h − G v_prev, 0)) per row.
    """
    return np.minimum(tightening, np.maximum(h - G @ previous, 0.0))


def rest_twists(linearisation, polygon, braking_time):
    """(matrix, offset) of the twists ū at rest after the brake, affine in v (N·m).

    Args:
        linearisation: The Linearisation of this period.
        polygon: The SupportPolygon.
        braking_time: T_b (s).

    Returns:
        (matrix, offset) with ū = matrix v + offset (N·m).
    """
    twist_rows = polygon.twist_matrix
    return (twist_rows @ linearisation.static_rate * braking_time, twist_rows @ linearisation.static)


def geometric_brake(command, period, braking_time, steps):
    """The commands of the brake after `command`: v (1 − Δt/T_b)^k for k = 1 … steps (rad/s).

    Args:
        command: v (rad/s).
        period: Δt (s).
        braking_time: T_b (s).
        steps: How many periods of the brake.

    Returns:
        steps × nv commands, one row per period (rad/s).
    """
    factors = (1.0 - period / braking_time) ** np.arange(1, steps + 1)
    return factors[:, np.newaxis] * np.asarray(command, dtype=float)[np.newaxis, :]


# What giving way on the rest rows costs the relaxed program: (m/s)² per N·m and per (N·m)²;
# far above any tracking gain, so that σ > 0 only where needed.
REST_SLACK = SlackPrice(penalty=1e3, curvature=1e3)
ZMP, REST_CENTRE_OF_MASS = "zmp", "rest_centre_of_mass"  # the rows' families


def stability_blocks(linearisation, polygon, settings) -> tuple[RowBlock, RowBlock]:
    """The rows of `stability_rows` as two RowBlocks.

    Args:
        linearisation: The Linearisation of this period.
        polygon: The SupportPolygon.
        settings: The ViabilitySettings.

    Returns:
        The ZMP's four blocks, which never give way, and the rest configuration's, which may
        give way at REST_SLACK (when the arm has moved faster than the linearisation of its
        rest configuration can follow).
    """
    G, h = stability_rows(linearisation, polygon, settings)
    moving = (STABILITY_ROW_BLOCKS - 1) * polygon.vertex_count
    return (RowBlock(G[:moving], h[:moving], family=ZMP),
            RowBlock(G[moving:], h[moving:], REST_SLACK, family=REST_CENTRE_OF_MASS))
