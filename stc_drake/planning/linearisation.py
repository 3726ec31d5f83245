"""The robot at configuration q after the previous command, affine in the next one: the data.

What the rows ask of the motion are its *loads*: the support wrench F^S = [f; τ] the ground
must give (paper eq. 5; trunk frame, N and N·m about the trunk origin) and the joints'
generalized forces (in the order of q̇_v; N·m, N for a prismatic joint), stacked in one vector
of 6 + nv. They are

    loads = inertia q̈_v + products + static,

with q̈_v = (v − v_prev)/Δt over the period, the velocity products at the previous command
and their rate, the loads at rest and their rate, and any external force on the end effector
through J(q)ᵀF (eq. 4). `LoadPoints` gives them, affine in v, at each point of the period
where the rows hold: its start and end, and the brake's start (with and without the velocity
products) and rest (`stc_drake.planning.rows.zmp`). `linearising` makes a Linearisation from
the plant once a period.
"""

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import cache, cached_property
from typing import NamedTuple

import numpy as np

from stc_drake.planning.pivot import PivotTerms
from stc_drake.planning.rows.uncertainty import PushTerms, StateChanges

FORCE_Z = 2  # the row of f_z in a wrench [f; τ]
WRENCH = slice(0, 6)  # the support wrench's rows of a load vector
START, END, BRAKING, BRAKING_WITHOUT_PRODUCTS, REST = range(5)  # the points of LoadPoints


class LoadPoints(NamedTuple):
    """The loads at the points of a period where the rows hold, each affine in the command v:
    loads_p = matrices[p] v + offsets[p] (module docstring).

    The points, in order: this period's START and its END (the arm moved by vΔt); the brake's
    start from v with its velocity products (BRAKING) and without them
    (BRAKING_WITHOUT_PRODUCTS), q̈_v = −v/T_b; and its REST configuration q + v T_b.

    Attributes:
        matrices: (5 × (6 + nv) × nv).
        offsets: (5 × (6 + nv)).
        rest_times: How long the loads at rest's rate acts at each point (s): 0, Δt at the
            period's end, T_b at the brake's rest.
    """

    matrices: np.ndarray
    offsets: np.ndarray
    rest_times: np.ndarray


@cache
def _point_coefficients(period: float, braking_time: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The LoadPoints of a period as weights: matrices on (inertia, products' rate, rest rate),
    offsets on (bias, static, inertia v_prev, products' rate v_prev), and the rest times."""
    dt, brake = period, braking_time
    matrices = np.array([[1 / dt, 1, 0], [1 / dt, 1, dt], [-1 / brake, 1, 0], [-1 / brake, 0, 0], [0, 0, brake]])
    offsets = np.array([[1, 0, -1 / dt, -1], [1, 0, -1 / dt, -1], [1, 0, 0, -1], [0, 1, 0, 0], [0, 1, 0, 0]])
    for weights in (matrices, offsets):
        weights.flags.writeable = False
    return matrices, offsets.astype(float), np.array([0.0, dt, 0.0, 0.0, brake])


@dataclass(eq=False)
class Linearisation:
    """The robot at configuration q, affine in the next command v = q̇_v (rad/s).

    The loads (module docstring) stack the support wrench [f; τ] and the joints' generalized
    forces; an external force on the end effector is part of their bias, static and static rate.

    Attributes:
        mass_matrix: M_v = Kᵀ M K (kg·m², per q̇_v).
        task_jacobian: J_v, world velocity of the end effector per q̇_v (3 × nv).
        end_effector: Its world position (m).
        load_terms: (3 × (6 + nv) × nv) the loads' inertia, per unit q̈_v; their velocity
            products' rate, per unit change of q̇_v from the previous command (the products are
            quadratic in q̇_v, so bias + rate (v − v_prev) misses them by exactly the products of
            v − v_prev); and the change of the loads at rest per unit of q̇_v held for one second
            (the joints' rows zero; the wheels' columns zero unless an external force turns with
            respect to the trunk, since the base's pose does not move the centre of mass in the
            trunk frame).
        load_constants: (2 × (6 + nv)) the loads at the previous command with q̈_v = 0 (the
            velocity products, gravity and the external force: the bias), and at rest at q.
        previous: The previous command (rad/s).
        period: Δt (s).
        braking_time: T_b (s) of the brake that certifies a command (`rows.zmp`).
        payload_terms: A callable returning the `unit_payload` terms (evaluated when first asked
            for), or None.
        clearance: (matrix, bound) of the obstacle rows matrix v ≤ bound (`clearance`), or None.
        push: What a horizontal force at the end effector adds (`PushTerms`), or None.
        pivots: The robot about each edge of its polygon (`pivot.PivotTerms`), or None.
        state_changes: How the LoadPoints change with a state read off (`StateChanges`), for a
            declared state error; or None.
        derived: What the row families derive from this Linearisation once a period (the
            payload's models), by name.
    """

    mass_matrix: np.ndarray
    task_jacobian: np.ndarray
    end_effector: np.ndarray
    load_terms: np.ndarray
    load_constants: np.ndarray
    previous: np.ndarray
    period: float
    braking_time: float
    payload_terms: "Callable[[], PayloadTerms] | None" = None
    clearance: tuple | None = None
    push: PushTerms | None = None
    pivots: PivotTerms | None = None
    state_changes: StateChanges | None = None
    derived: dict = field(default_factory=dict, init=False, repr=False)

    @cached_property
    def points(self) -> LoadPoints:
        """The LoadPoints of this period: one product of the loads' terms for the matrices, one for
        the offsets."""
        on_matrices, on_offsets, rest_times = _point_coefficients(self.period, self.braking_time)
        terms = self.load_terms
        _, size, nv = terms.shape
        matrices = (on_matrices @ terms.reshape(3, -1)).reshape(-1, size, nv)
        rates = terms[:2] @ self.previous  # the inertia's and the products' rate's at v_prev
        offsets = on_offsets @ np.concatenate([self.load_constants, rates])
        return LoadPoints(matrices, offsets, rest_times)

    @cached_property
    def unit_payload(self) -> "PayloadTerms | None":
        """What 1 kg more at the end effector's origin adds (PayloadTerms), or None."""
        return None if self.payload_terms is None else self.payload_terms()

    def with_payload(self, mass: float) -> "Linearisation":
        """This Linearisation of a robot carrying `mass` (kg) more at its end effector's origin
        (less, for a negative mass), the point mass moving with the end effector.

        Args:
            mass: The extra mass (kg).

        Returns:
            The Linearisation of the heavier robot (its velocity products those of this one).
        """
        extra = self.unit_payload
        return replace(self, payload_terms=lambda: extra, load_terms=self.load_terms + mass * extra.load_terms,
                       load_constants=self.load_constants + mass * extra.load_static)

    @property
    def load_inertia(self) -> np.ndarray:
        """The loads per unit q̈_v ((6 + nv) × nv)."""
        return self.load_terms[0]

    @property
    def load_products_rate(self) -> np.ndarray:
        """The velocity products' loads per unit change of q̇_v ((6 + nv) × nv)."""
        return self.load_terms[1]

    @property
    def load_static_rate(self) -> np.ndarray:
        """The change of the loads at rest per unit of q̇_v held for one second ((6 + nv) × nv)."""
        return self.load_terms[2]

    @property
    def load_bias(self) -> np.ndarray:
        """The loads at the previous command with q̈_v = 0 (6 + nv)."""
        return self.load_constants[0]

    @property
    def load_static(self) -> np.ndarray:
        """The loads at rest at q (6 + nv)."""
        return self.load_constants[1]

    def command_wrench(self) -> tuple[np.ndarray, np.ndarray]:
        """(matrix, offset) of the support wrench over this period, q̈_v = (v − v_prev)/Δt: [f; τ] =
        matrix v + offset (6 × nv and 6; N, N·m)."""
        return self.points.matrices[START, WRENCH], self.points.offsets[START, WRENCH]

    def command_joint_forces(self) -> tuple[np.ndarray, np.ndarray]:
        """(matrix, offset) of the joints' generalized forces over this period (nv × nv and nv; N·m, N)."""
        return self.points.matrices[START, 6:], self.points.offsets[START, 6:]

    def braking_wrench(self) -> tuple[np.ndarray, np.ndarray]:
        """(matrix, offset) of the support wrench as the brake starts from v: q̈_v = −v/T_b, the
        velocity products those of v."""
        return self.points.matrices[BRAKING, WRENCH], self.points.offsets[BRAKING, WRENCH]

    def braking_joint_forces(self) -> tuple[np.ndarray, np.ndarray]:
        """(matrix, offset) of the joints' generalized forces as the brake starts from v."""
        return self.points.matrices[BRAKING, 6:], self.points.offsets[BRAKING, 6:]

    @property
    def inertia(self) -> np.ndarray:
        """The support wrench per unit q̈_v (6 × nv)."""
        return self.load_inertia[WRENCH]

    @property
    def bias(self) -> np.ndarray:
        """The support wrench at the previous command with q̈_v = 0 (6)."""
        return self.load_bias[WRENCH]

    @property
    def products_rate(self) -> np.ndarray:
        """The velocity products' wrench per unit change of q̇_v (6 × nv)."""
        return self.load_products_rate[WRENCH]

    @property
    def static(self) -> np.ndarray:
        """The support wrench at rest at q (6)."""
        return self.load_static[WRENCH]

    @property
    def static_rate(self) -> np.ndarray:
        """The change of the wrench at rest per unit of q̇_v held for one second (6 × nv)."""
        return self.load_static_rate[WRENCH]

    @property
    def joint_inertia(self) -> np.ndarray:
        """The joints' generalized forces per unit q̈_v (nv × nv)."""
        return self.load_inertia[6:]

    @property
    def joint_bias(self) -> np.ndarray:
        """The joints' generalized forces at the previous command with q̈_v = 0 (nv)."""
        return self.load_bias[6:]

    @property
    def joint_products_rate(self) -> np.ndarray:
        """The change of the joints' velocity products per unit change of q̇_v (nv × nv)."""
        return self.load_products_rate[6:]

    @property
    def joint_static(self) -> np.ndarray:
        """The joints' generalized forces at rest at q (nv)."""
        return self.load_static[6:]

    @property
    def weight(self) -> float:
        """f_z at rest (N): the robot's weight m·g, less any upward external force."""
        return float(self.load_static[FORCE_Z])


class PayloadTerms(NamedTuple):
    """What a point mass of 1 kg at the end effector's origin adds to a Linearisation's loads.

    Attributes:
        load_terms: As `Linearisation.load_terms` (3 × (6 + nv) × nv): its inertia, moving with
            the end effector (J_v q̈_v), no velocity products (left out), and the rate of its
            weight's share.
        load_static: At rest (6 + nv): its weight; the bias gains as much.
    """

    load_terms: np.ndarray
    load_static: np.ndarray
