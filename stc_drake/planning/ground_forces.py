"""What the ground must give each support: normal loads, the wheels' grip and their motors' torque.

Pure numpy. The support wrench F^S = [f; τ] (trunk frame, N and N·m about the
trunk origin) is the sum of the ground's forces at the supports: a normal load
N_i at every support i (the support polygon's vertices, and the wheels' contact
points where they are not vertices), and a horizontal force t_j at each wheel
(the casters roll and swivel, so they carry none). With the forces stacked as

    z = (N_1 … N_n, t_Lx, t_Ly, t_Rx, t_Ry)       (trunk frame, N)

the balance is E z = F^S, six equations in n + 4 unknowns, and the rows take
z = E⁺ F^S + Z w. Both wheels sit on the axle and the casters carry no
horizontal force, so f_x and τ_z fix the wheels' longitudinal forces, and f_y
only the sum of their lateral ones: the split between the two is indeterminate.
With three supports (the reference robot) the loads are fixed by the wrench,
and that split is all of w. With more (TIAGo's six) statics leaves the loads
indeterminate too, and the planner shares them one of two ways (`LOAD_SHARING`):
"free", w along all n − 2 directions of E's null space, so that the rows ask
that *some* split meet them (the least the rows can ask; the ground may share
the load otherwise); or "stiff", w the wheels' split alone and the loads E⁺'s,
those of a rigid robot on equally stiff supports on a rigid, level ground,
affine in the supports' positions (what the contact plant's point contacts give
while every support touches; a support it unloads is held at the floor, where
"free" would let it lift). Each point at which a wrench is checked gets its own
w, decision variables of the QP. On many supports shared freely the loads of
the supports that are not wheels are eliminated (`eliminated_rows`): the rows then
ask the same of the wrench with three variables per point, whatever n (from
eight supports on).

The rows on z, at each such point:
    N_i ≥ N_min                                      the support-force floor;
    c_m · t_j ≤ μ cos(π/M) N_j,  m = 1 … M            the wheel's friction cone, by the
                                                     M-gon inscribed in its circle;
    |τ_j + r t_jx| ≤ e_j                             the wheel motor's torque: the wheel
                                                     joint's own generalized force τ_j
                                                     (its inertia) plus the ground's
                                                     force times the radius r.
"""

from dataclasses import dataclass, field

import numpy as np
from pydrake.solvers import ClarabelSolver, MathematicalProgram

from stc_drake.geometry.differential_drive import WHEEL_COUNT
from stc_drake.geometry.hull import clockwise_hull
from stc_drake.planning.qp import RowBlock, SlackPrice

LOAD_SHARING = ("free", "stiff")  # how the loads on more than three supports are shared (module docstring)
FRICTION_CONE_FACES = 8  # M: the inscribed polygon misses the circle by 1 − cos(π/8) = 7.6 %
SAME_POINT = 1e-6  # m: a wheel's contact point this close to a vertex is that vertex
ELIMINATED_FREEDOM = 3  # the free variables per point with the other loads eliminated: N_L, N_R and the lateral split
# What giving way on the ground rows costs the relaxed program: per N or
# N·m and per its square, far above any tracking gain, so that σ > 0 only where no command meets them.
GROUND_SLACK = SlackPrice(penalty=1e3, curvature=1e3)
SUPPORT_FLOOR, TRACTION, WHEEL_TORQUE = "support_floor", "traction", "wheel_torque"  # the rows' families


@dataclass(frozen=True)
class GroundContacts:
    """The supports and how the ground's forces at them make the support wrench.

    Attributes:
        points: The n supports in the trunk frame (m), the polygon's vertices first.
        wheels: The index in `points` of the left and the right wheel's contact.
        balance: E (6 × (n + 4)): F^S = E z (module docstring).
        particular: E⁺ ((n + 4) × 6), the least-squares split of a wrench: the loads of equally
            stiff supports, the lateral force shared equally between the wheels.
        freedom: Z, the splits the rows may choose, which add no wrench: E's null space
            ((n + 4) × (n − 2)) for "free" load sharing, the wheels' lateral split alone
            ((n + 4) × 1) for "stiff".
    """

    points: np.ndarray
    wheels: tuple
    balance: np.ndarray
    particular: np.ndarray
    freedom: np.ndarray

    @classmethod
    def of(cls, polygon, geometry, sharing: str = "free") -> "GroundContacts":
        """The GroundContacts of a robot: its polygon's vertices, and its wheels' contacts.

        Args:
            polygon: The SupportPolygon (trunk frame, m).
            geometry: The DifferentialDriveGeometry (m): the wheels touch the ground at
                (axle_offset, ±half_track) in the polygon's plane, the left one at +y.
            sharing: How the loads on more than three supports are shared, one of LOAD_SHARING.

        Returns:
            The GroundContacts.
        """
        points = [np.asarray(vertex, dtype=float) for vertex in polygon.vertices]
        wheels = []
        for side in (1.0, -1.0):  # left, right
            contact = np.array([geometry.axle_offset, side * geometry.half_track, polygon.height])
            gaps = [np.linalg.norm(point - contact) for point in points]
            if min(gaps) <= SAME_POINT:
                wheels.append(int(np.argmin(gaps)))
            else:
                points.append(contact)
                wheels.append(len(points) - 1)
        points = np.array(points)
        balance = balance_matrix(points, wheels)
        n = len(points)
        if sharing == "free":
            _, singular, right = np.linalg.svd(balance)
            freedom = right[int(np.sum(singular > 1e-9 * singular[0])):].T
        else:
            freedom = np.zeros((n + 2 * WHEEL_COUNT, 1))
            freedom[n + 1, 0], freedom[n + 3, 0] = 1.0, -1.0  # t_Ly up, t_Ry down by as much
        return cls(points=points, wheels=tuple(wheels), balance=balance, particular=np.linalg.pinv(balance),
                   freedom=freedom)

    @property
    def count(self) -> int:
        """n, the number of supports."""
        return self.points.shape[0]

    def loads(self, wrench) -> np.ndarray:
        """The least-squares split E⁺ F^S of a support wrench [f; τ] (N, N·m): z (N).

        Its loads are those the rows hold (the only ones on three supports); its lateral wheel
        forces one split of many.
        """
        return self.particular @ np.asarray(wrench, dtype=float)


def balance_matrix(points, wheels) -> np.ndarray:
    """E (6 × (n + 4)): the wrench [f; τ] about the trunk origin of z = (N…, t_Lx, t_Ly, t_Rx, t_Ry).

    Args:
        points: The n supports (trunk frame, m).
        wheels: The indices of the left and the right wheel's contact in `points`.

    Returns:
        E.
    """
    n = len(points)
    E = np.zeros((6, n + 2 * WHEEL_COUNT))
    for i, (x, y, _) in enumerate(points):
        E[:, i] = [0.0, 0.0, 1.0, y, -x, 0.0]
    for j, index in enumerate(wheels):
        x, y, z = points[index]
        E[:, n + 2 * j] = [1.0, 0.0, 0.0, 0.0, z, -y]  # p × x̂
        E[:, n + 2 * j + 1] = [0.0, 1.0, 0.0, -z, 0.0, x]  # p × ŷ
    return E


def wheel_drive_torques(contacts: GroundContacts, wrench, wheel_radius: float) -> np.ndarray:
    """r t_jx per wheel (N·m): what the ground's longitudinal force on each wheel asks of its motor.

    Both wheels sit on the axle and the casters carry no horizontal force, so f_x and τ_z of
    the support wrench fix t_Lx and t_Rx whatever the split (E⁺ gives them).

    Args:
        contacts: The GroundContacts.
        wrench: The support wrench [f; τ] (trunk frame; N, N·m).
        wheel_radius: r (m).

    Returns:
        (left, right) (N·m).
    """
    n = contacts.count
    return wheel_radius * contacts.loads(wrench)[[n, n + 2]]


@dataclass(frozen=True)
class GroundLimits:
    """What the ground and the wheel motors can give.

    Attributes:
        min_support_force: N_min (N), the least normal load of every support: one for all, or
            one per support.
        friction: μ at the wheels, or None for no friction cone.
        wheel_efforts: The left and right wheel motor's torque limit (N·m; inf for none).
        wheel_radius: r (m).
    """

    min_support_force: float | np.ndarray
    friction: float | None
    wheel_efforts: tuple
    wheel_radius: float


def split_rows(contacts: GroundContacts, limits: GroundLimits):
    """(C, D, d): the rows C z + D τ_w ≤ d on a split z and the wheel joints' own forces τ_w.

    Args:
        contacts: The GroundContacts.
        limits: The GroundLimits.

    Returns:
        C (k × (n + 4)), D (k × 2), d (k) and the family of each row: SUPPORT_FLOOR, TRACTION
        and WHEEL_TORQUE, in that order.
    """
    n = contacts.count
    size = n + 2 * WHEEL_COUNT
    C, D, d = [], [], []
    floors = np.broadcast_to(limits.min_support_force, (n,))
    for i in range(n):
        row = np.zeros(size)
        row[i] = -1.0
        C.append(row)
        D.append(np.zeros(WHEEL_COUNT))
        d.append(-floors[i])
    if limits.friction is not None:
        grip = limits.friction * np.cos(np.pi / FRICTION_CONE_FACES)
        for j, index in enumerate(contacts.wheels):
            for angle in 2.0 * np.pi * np.arange(FRICTION_CONE_FACES) / FRICTION_CONE_FACES:
                row = np.zeros(size)
                row[n + 2 * j], row[n + 2 * j + 1], row[index] = np.cos(angle), np.sin(angle), -grip
                C.append(row)
                D.append(np.zeros(WHEEL_COUNT))
                d.append(0.0)
    cones = len(d) - n
    for j, effort in enumerate(limits.wheel_efforts):
        if not np.isfinite(effort):
            continue
        for sign in (1.0, -1.0):
            row, coupling = np.zeros(size), np.zeros(WHEEL_COUNT)
            row[n + 2 * j], coupling[j] = sign * limits.wheel_radius, sign
            C.append(row)
            D.append(coupling)
            d.append(effort)
    families = (SUPPORT_FLOOR,) * n + (TRACTION,) * cones + (WHEEL_TORQUE,) * (len(d) - n - cones)
    return np.array(C), np.array(D), np.array(d), families


@dataclass(frozen=True)
class GroundRows:
    """`split_rows` of one GroundContacts and GroundLimits, made once into the rows a period
    imposes on a wrench F^S, a split w and the wheels' forces τ_w.

    Their bounds come from the split rows' own, each less a margin (a model error's worst case
    on its row on the wrench, C E⁺): the imposed rows' bound is K (d − margins). The rows on a
    point's wrench and wheel forces are laid out once (`on_loads`). As made by
    `of`, the imposed rows are either the split rows themselves, C (E⁺ F^S + Z w) + D τ_w ≤ d
    with w along Z (K the identity), or, on many supports shared freely, those rows with the
    loads of the supports that are not wheels eliminated (`eliminated_rows`).

    Attributes:
        split_on_wrench: C E⁺ (k × 6): the split rows on the wrench, on which margins are taken.
        split_bound: d (k).
        on_wrench: The imposed rows on the wrench (k' × 6).
        on_split: The imposed rows on the split w (k' × free).
        on_wheels: The imposed rows on the wheels' forces τ_w (k' × 2).
        from_split: K (k' × k, ≥ 0), or None for the identity.
        families: The family of each imposed row.
        supports: How many supports there are (the first split rows are their floors).
        on_loads: The imposed rows on a point's wrench and wheel joints' forces [f; τ; τ_w]
            (k' × 8), laid out once: every period's rows are these times the points' loads.
    """

    split_on_wrench: np.ndarray
    split_bound: np.ndarray
    on_wrench: np.ndarray
    on_split: np.ndarray
    on_wheels: np.ndarray
    from_split: np.ndarray | None
    families: tuple
    supports: int
    on_loads: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        object.__setattr__(self, "on_loads", np.concatenate([self.on_wrench, self.on_wheels], axis=1))

    @classmethod
    def of(cls, contacts: GroundContacts, limits: GroundLimits) -> "GroundRows":
        """The GroundRows of `contacts` within `limits`: with the other supports' loads
        eliminated (`eliminated_rows`) where that at least halves the split's variables, from
        n − 2 to 3 on eight supports or more. On fewer (TIAGo's six) the few it saves are not
        worth a change of the programs, so the split stays.

        Args:
            contacts: The GroundContacts.
            limits: The GroundLimits.

        Returns:
            The GroundRows.
        """
        C, D, d, families = split_rows(contacts, limits)
        split_on_wrench = C @ contacts.particular
        halved = contacts.freedom.shape[1] >= 2 * ELIMINATED_FREEDOM
        eliminated = eliminated_rows(contacts, C, D, families) if halved else None
        if eliminated is not None:
            on_wrench, on_split, on_wheels, from_split, imposed_families = eliminated
            return cls(split_on_wrench, d, on_wrench, on_split, on_wheels, from_split, imposed_families,
                       contacts.count)
        return cls(split_on_wrench, d, split_on_wrench, C @ contacts.freedom, D, None, families, contacts.count)

    def point_blocks(self, matrices: np.ndarray, offsets: np.ndarray, slack: SlackPrice | None = None,
                     tightenings: np.ndarray | None = None, floors: np.ndarray | None = None) -> list[RowBlock]:
        """The RowBlocks asking that each point's wrench have a split meeting these rows, each point
        with its own split w (the block's own variables), made for all points in a few products.

        Args:
            matrices: Each point's support wrench and wheel joints' forces per unit v
                (points × 8 × nv: [f; τ], then τ_w; N, N·m).
            offsets: Theirs at v = 0 (points × 8).
            slack: The SlackPrice at which each block may give way (None: never).
            tightenings: What to take off each point's split rows' bounds (points × k: a model
                error's worst case on each row), or None for nothing.
            floors: Every support's floor N_i ≥ floors_i (N) in place of the limits' own, or None.

        Returns:
            One RowBlock per point, k' rows on v, and on that point's split w.
        """
        bounds_of_split = self._floored(floors)  # one for all points, or one row per point
        if tightenings is not None:
            bounds_of_split = bounds_of_split - tightenings
        if self.from_split is not None:
            bounds_of_split = bounds_of_split @ self.from_split.T
        on_command = self.on_loads @ matrices  # points × k' × nv
        bounds = bounds_of_split - offsets @ self.on_loads.T  # points × k'
        return [RowBlock(matrix, bound, slack, self.on_split, self.families)
                for matrix, bound in zip(on_command, bounds)]

    def _floored(self, floors):
        """d, every support's floor −floors_i (N) in place of the limits' own where `floors` is given."""
        if floors is None:
            return self.split_bound
        split_bound = self.split_bound.copy()
        split_bound[:self.supports] = -np.asarray(floors, dtype=float)
        return split_bound


def eliminated_rows(contacts: GroundContacts, C, D, families):
    """The split rows C z + D τ_w ≤ d with the loads of the supports that are not wheels
    eliminated, or None where their hull is not a polygon.

    Those loads N_o enter only their floors −N_o ≤ −d_o and the balance. The balance's f_x, f_y
    and τ_z leave them out: they fix the wheels' part z_w = (N_L, N_R, t_L, t_R) up to three
    directions u, z_w = P F^S + U u. What f_z, τ_x and τ_y leave for the others, the residual
    r = S (F^S − E_w z_w), must then be what loads at or above their floors give: r − S E_o N_min
    in the cone of the columns g_i = (1, y_i, −x_i), the loads' ZMP inside the hull of their
    points. That is one row φ·r ≤ φ·(S E_o N_min) per edge of the hull (outward normal n, offset
    h: φ = (−h, n_y, −n_x)), and the floors' bounds enter it through K_i = −φ·g_i ≥ 0 (point i's
    distance inside that edge, m); each such row is divided by Σ_i K_i, so that it is in newtons
    of floor. The wheels' own rows (their floors, friction cones and motor torques) stay, on z_w.
    The same wrenches and wheel forces meet these rows as the split rows, with ELIMINATED_FREEDOM
    free variables where the split has n − 2; and a slack σ on every row admits the same as it does on every
    split row.

    Args:
        contacts: The GroundContacts, shared freely.
        C, D: The split rows (`split_rows`), d left out: the imposed rows take K (d − margins).
        families: The split rows' families.

    Returns:
        (on_wrench, on_split, on_wheels, K, families) of the imposed rows, or None.
    """
    n = contacts.count
    others = [i for i in range(n) if i not in contacts.wheels]
    hull = clockwise_hull(contacts.points[others, :2])
    if len(hull) < 3:
        return None
    wheel_part = list(contacts.wheels) + list(range(n, n + 2 * WHEEL_COUNT))
    E = contacts.balance
    in_plane, out_of_plane = [0, 1, 5], [2, 3, 4]  # f_x, f_y, τ_z; f_z, τ_x, τ_y
    fixing = E[np.ix_(in_plane, wheel_part)]
    _, singular, right = np.linalg.svd(fixing)
    if np.sum(singular > 1e-9 * singular[0]) < len(in_plane):
        return None
    P = np.zeros((len(wheel_part), 6))
    P[:, in_plane] = np.linalg.pinv(fixing)
    U = right[len(in_plane):].T
    residual = np.eye(6)[out_of_plane] - E[np.ix_(out_of_plane, wheel_part)] @ P  # r = residual F − … U u
    residual_split = -E[np.ix_(out_of_plane, wheel_part)] @ U
    edges = np.roll(hull, -1, axis=0) - hull
    normals = np.column_stack([-edges[:, 1], edges[:, 0]]) / np.linalg.norm(edges, axis=1)[:, None]
    offsets = np.sum(normals * hull, axis=1)
    phi = np.column_stack([-offsets, normals[:, 1], -normals[:, 0]])
    on_others = np.zeros(C.shape[0], dtype=bool)
    on_others[others] = True
    kept = ~on_others
    if np.any(C[np.ix_(kept, others)]) or np.any(D[on_others]):
        return None  # an other support in a row besides its floor: not the rows this eliminates
    kept_rows = C[np.ix_(kept, wheel_part)]
    K = np.zeros((hull.shape[0] + int(np.sum(kept)), C.shape[0]))
    K[np.arange(hull.shape[0])[:, None], others] = -(phi @ E[np.ix_(out_of_plane, others)])
    K[hull.shape[0] + np.arange(int(np.sum(kept))), np.flatnonzero(kept)] = 1.0
    K = np.maximum(K, 0.0)
    # Each edge's row in newtons of floor: divided by Σ_i K_i, a slack σ on it gives way as σ on
    # every floor of the split rows does (K (d − m + σ) = K (d − m) + σ Σ_i K_i), so that the
    # programs that may give way pay the same for it.
    scale = np.concatenate([K[:hull.shape[0]].sum(axis=1), np.ones(int(np.sum(kept)))])[:, None]
    on_wrench = np.vstack([phi @ residual, kept_rows @ P]) / scale
    on_split = np.vstack([phi @ residual_split, kept_rows @ U]) / scale
    on_wheels = np.vstack([np.zeros((hull.shape[0], WHEEL_COUNT)), D[kept]])
    imposed = (SUPPORT_FLOOR,) * hull.shape[0] + tuple(f for f, keep in zip(families, kept) if keep)
    return on_wrench, on_split, on_wheels, K / scale, imposed


def shortfall(contacts: GroundContacts, limits: GroundLimits, wrench, wheel_forces=(0.0, 0.0)) -> float:
    """How far the best split of a support wrench misses `split_rows`: min over w of the largest
    row C z + D τ_w − d (N or N·m; ≤ 0 when some split meets them all).

    Args:
        contacts: The GroundContacts.
        limits: The GroundLimits.
        wrench: The support wrench [f; τ] (trunk frame; N, N·m).
        wheel_forces: The wheel joints' own generalized forces τ_w (N·m), 0 at rest.

    Returns:
        The shortfall.
    """
    loads = np.concatenate([np.asarray(wrench, dtype=float), np.asarray(wheel_forces, dtype=float)])
    block, = GroundRows.of(contacts, limits).point_blocks(np.zeros((1, loads.size, 1)), loads[np.newaxis])
    return block_shortfall(block)


def block_shortfall(block: RowBlock) -> float:
    """How far a block of rows misses at v = 0 with the best choice of its own variables w: min over w
    of the largest row auxiliary·w − bound (the rows' units; ≤ 0 when some w meets them all).

    Args:
        block: The RowBlock, whose rows at v = 0 are `auxiliary` w ≤ `bound`.

    Returns:
        The shortfall.
    """
    program = MathematicalProgram()
    worst = program.NewContinuousVariables(1, "worst")[0]
    program.AddLinearCost(worst)
    count = block.count
    if block.own_variables:
        w = program.NewContinuousVariables(block.own_variables, "w")
        program.AddLinearConstraint(np.hstack([block.auxiliary, -np.ones((count, 1))]), np.full(count, -np.inf),
                                    block.bound, np.append(w, worst))
    else:
        program.AddLinearConstraint(-np.ones((count, 1)), np.full(count, -np.inf), block.bound, [worst])
    result = ClarabelSolver().Solve(program)
    if not result.is_success():
        raise RuntimeError(f"the ground's split could not be solved for: {result.get_solution_result()}")
    return float(result.GetSolution(worst))


def kept_floors(contacts: GroundContacts, limits: GroundLimits, static_wrench) -> np.ndarray:
    """The floor each support keeps while the robot moves: N_min, or its load at rest now where
    that is less, so that a support below the floor is never unloaded further.

    Its load at rest is that of E⁺'s split of the wrench at rest (the only one on three supports).

    Args:
        contacts: The GroundContacts.
        limits: The GroundLimits.
        static_wrench: The support wrench at rest at q [f; τ] (N, N·m).

    Returns:
        One floor per support (N), never below 0.
    """
    loads = contacts.loads(static_wrench)[:contacts.count]
    return np.minimum(np.maximum(loads, 0.0), limits.min_support_force)
