"""The model errors the rows hold for: the payload's models, and how much a centre of mass off
by |Δc| or a push at the hand tightens a row.

Pure numpy. Rows w·F ≤ b on the support wrench F = [f; τ] (trunk frame; N, N·m about its
origin) tighten:

- for a centre of mass off by up to |Δc| (m) along the trunk's x and y: moved by Δc, the weight
  W adds the moment (Δc_y W, −Δc_x W, 0), so that the worst case adds |Δc| W (|w_τx| + |w_τy|);
- for a horizontal force F = (F_x, F_y, 0) (N, world frame) at the end effector's origin of
  up to P (N) in any direction: it adds Γ F + τ R(F) v to the wrench of a point of the period
  (`PushTerms`), τ being how long the rest wrench's rate acts there (0 now and as the brake
  starts, Δt at the period's end, T_b at the brake's rest). The worst case of a row,
  P ‖w Γ + τ (w R_x v, w R_y v)‖, is not linear in v; with v within one period's
  acceleration step s of the previous command v_p (every program's box is), it is at most

      P (‖w Γ + τ (w R_x v_p, w R_y v_p)‖ + τ ‖(|w R_x| s, |w R_y| s)‖).

  An arm joint's torque changes by −(J_vᵀ F)_j, at most P ‖(J_v)_xy,j‖.

- for a state read with each arm joint off by up to δ_j (rad, m; the estimate's error): the
  loads of every point at q ± δ_j e_j, less those at q, are each affine in v (`StateChanges`);
  a row r moves by at most Σ_j max± |r (ΔA_j± v + Δb_j±)|, and with v within a step s of v_p,

      Σ_j max± (|r (ΔA_j± v_p + Δb_j±)| + |r ΔA_j±| s).

  Each joint's change is taken whole, its curvature with it; what joints off together add
  beyond their sum (δ_i δ_j times the loads' mixed second derivatives) is left out.

A payload whose mass is off by up to Δm (kg) is two models of the robot, the lightest and the
heaviest (the rows are linear in the mass), the lightest carrying no less than nothing: each
family holds its rows for both.
"""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PushTerms:
    """What a horizontal world force at the end effector adds to a Linearisation's wrenches.

    Attributes:
        share: Γ (6 × 2): the support wrench's change [f; τ] (trunk frame) per N of F_x and of F_y.
        rates: (R_x, R_y) (2 × 6 × nv): the rate of each column of Γ per unit q̇_v held for one second.
    """

    share: np.ndarray
    rates: np.ndarray


@dataclass(frozen=True)
class StateChanges:
    """How a Linearisation's LoadPoints change with the state read off: for each arm joint with a
    declared error, its loads at q + δ_j e_j and at q − δ_j e_j less those at q.

    Attributes:
        matrices: (joints × 2 × points × loads × nv), the change of `LoadPoints.matrices`.
        offsets: (joints × 2 × points × loads), the change of `LoadPoints.offsets`.
    """

    matrices: np.ndarray
    offsets: np.ndarray


@dataclass(frozen=True)
class StateErrorBound:
    """A state read with each arm joint off by up to `joint_error`.

    Attributes:
        joint_error: δ per entry of q̇_v (rad, m; 0 for the wheels).
        steps: s, the most each entry of q̇_v changes in one period (rad/s).
    """

    joint_error: np.ndarray
    steps: np.ndarray

    def load_tightenings(self, rows, linearisation, points, loads=slice(None)) -> np.ndarray:
        """How much rows r·L ≤ b on `loads` of the load vectors tighten at `points` (module docstring).

        Args:
            rows: The rows r (k × the selected loads).
            linearisation: The Linearisation, with its `state_changes`.
            points: The LoadPoints' points (an index array or a slice).
            loads: Which entries of a load vector the rows are on.

        Returns:
            (points × k) amounts, the rows' units.
        """
        changes = linearisation.state_changes
        matrices = changes.matrices[:, :, points][..., loads, :]  # joints × 2 × p × l × nv
        offsets = changes.offsets[:, :, points][..., loads]  # joints × 2 × p × l
        rows = np.asarray(rows)
        moved = np.einsum("kl,jsplv->jspkv", rows, matrices)
        at_previous = moved @ linearisation.previous + offsets @ rows.T
        return (np.abs(at_previous) + np.abs(moved) @ self.steps).max(axis=1).sum(axis=0)


@dataclass(frozen=True)
class PushBound:
    """A push of up to `force` N at the end effector, horizontal and in any direction.

    Attributes:
        force: P (N).
        steps: s, the most each entry of q̇_v changes in one period (rad/s).
    """

    force: float
    steps: np.ndarray

    def wrench_tightening(self, rows, linearisation, rest_time: float) -> np.ndarray:
        """How much rows w·F^S ≤ b of a point of the period tighten (module docstring).

        Args:
            rows: The rows w (k × 6), on [f; τ] in the trunk frame.
            linearisation: The Linearisation, with its `push` terms.
            rest_time: τ (s) of the point.

        Returns:
            The k amounts (the rows' units).
        """
        return self.wrench_tightenings(rows, linearisation, np.array([rest_time]))[0]

    def wrench_tightenings(self, rows, linearisation, rest_times) -> np.ndarray:
        """`wrench_tightening` of the same rows at several points, one row of amounts per rest time."""
        push, previous = linearisation.push, linearisation.previous
        rows = np.asarray(rows)
        worst = rows @ push.share  # k × 2
        amounts = np.empty((len(rest_times), rows.shape[0]))
        rates = np.stack([rows @ rate for rate in push.rates])  # 2 × k × nv
        at_previous, reach = (rates @ previous).T, np.linalg.norm((np.abs(rates) @ self.steps).T, axis=1)
        for point, rest_time in enumerate(rest_times):
            if rest_time:
                amounts[point] = (np.linalg.norm(worst + rest_time * at_previous, axis=1) + rest_time * reach)
            else:
                amounts[point] = np.linalg.norm(worst, axis=1)
        return self.force * amounts

    def joint_tightening(self, linearisation, joints) -> np.ndarray:
        """How much each of `joints`' torque rows ±τ_j ≤ e_j tightens: P ‖(J_v)_xy,j‖ (N·m, N).

        Args:
            linearisation: The Linearisation, whose task Jacobian J_v gives the arm joints' lever.
            joints: Indices into q̇_v of arm joints.

        Returns:
            One amount per joint.
        """
        return self.force * np.linalg.norm(linearisation.task_jacobian[:2, joints], axis=0)


def centre_of_mass_tightening(wrench_rows, error, weight) -> np.ndarray:
    """How much rows r·F ≤ b of a support wrench tighten for a centre of mass off by up to
    `error` (m) along the trunk's x and y: error·W·(|r_τx| + |r_τy|) (module docstring).

    Args:
        wrench_rows: The rows r (k × 6), on [f; τ].
        error: |Δc| (m).
        weight: W (N).

    Returns:
        The k amounts (the rows' units).
    """
    rows = np.asarray(wrench_rows)
    return error * weight * (np.abs(rows[:, 3]) + np.abs(rows[:, 4]))


def kept_tightening(G, h, tightening, previous) -> np.ndarray:
    """A model error's tightening of rows G v ≤ h, capped at the room the previous command leaves.

    A robot of the declared set with less room than the worst case is then kept no worse off
    than the previous command leaves it, never below the nominal rows; the rest rows, which the
    relaxed program lets give way, lead it back into room. Without the cap a start inside the
    nominal margin but not the set's would leave no command at all.

    Args:
        G: The rows (k × nv), or a stack of them (… × k × nv).
        h: Their nominal bounds (k, or … × k).
        tightening: The model error's worst case per row (as h; ≥ 0).
        previous: The previous command (rad/s).

    Returns:
        min(tightening, max(h − G v_prev, 0)) per row.
    """
    return np.minimum(tightening, np.maximum(h - G @ previous, 0.0))


@dataclass(frozen=True)
class Uncertainty:
    """The model errors a planner's rows hold for (`controller.uncertainty`), as the families use them.

    Attributes:
        centre_of_mass: |Δc| (m), or 0.
        push: The PushBound, or None.
        payload_error: Δm (kg), or 0.
        payload_mass: The nominal payload's mass (kg): the lightest model carries no less than nothing.
        state: The StateErrorBound of a state read off, or None.
    """

    centre_of_mass: float = 0.0
    push: PushBound | None = None
    payload_error: float = 0.0
    payload_mass: float = 0.0
    state: StateErrorBound | None = None

    @property
    def declared(self) -> bool:
        """Whether any error is declared."""
        return bool(self.centre_of_mass or self.push is not None or self.payload_error or self.state is not None)

    @property
    def tightens(self) -> bool:
        """Whether a wrench row tightens: a centre of mass off, a push, or a state read off."""
        return bool(self.centre_of_mass or self.push is not None or self.state is not None)

    def load_tightening(self, rows, linearisation, points) -> np.ndarray | None:
        """The tightening of rows on whole load vectors (a joint's torque rows) at `points` by a push
        and a state read off (points × k), or None where neither is declared.

        Args:
            rows: The rows (k × loads), each ± one joint's generalized force.
            linearisation: The Linearisation.
            points: The LoadPoints' points (an index array).
        """
        if self.push is None and self.state is None:
            return None
        rows = np.asarray(rows)
        amounts = np.zeros((len(points), rows.shape[0]))
        if self.push is not None:
            levers = self.push.joint_tightening(linearisation, np.arange(rows.shape[1] - 6))
            amounts += np.abs(rows[:, 6:]) @ levers  # each ± row of a joint, that joint's lever
        if self.state is not None:
            amounts += self.state.load_tightenings(rows, linearisation, points)
        return amounts

    def models(self, linearisation) -> tuple:
        """The Linearisations the rows must hold for: this one, or those of the lightest and the
        heaviest payload, made once for a Linearisation whatever the number of families asking."""
        if not self.payload_error:
            return (linearisation,)
        memo = linearisation.derived
        key = ("payload models", self.payload_error, self.payload_mass)
        if key not in memo:
            memo[key] = (linearisation.with_payload(-min(self.payload_error, self.payload_mass)),
                         linearisation.with_payload(self.payload_error))
        return memo[key]

    def wrench_tightening(self, rows, linearisation, points) -> np.ndarray | None:
        """The centre of mass's, the push's and the state error's tightening of wrench rows at the
        LoadPoints' `points` (an index array or a slice; points × k), or None where none is declared
        (`tightens`)."""
        if not self.tightens:
            return None
        rest_times = np.atleast_1d(linearisation.points.rest_times[points])
        amounts = np.zeros((len(rest_times), np.shape(rows)[0]))
        if self.centre_of_mass:
            amounts += centre_of_mass_tightening(rows, self.centre_of_mass, linearisation.weight)
        if self.push is not None:
            amounts += self.push.wrench_tightenings(rows, linearisation, rest_times)
        if self.state is not None:
            amounts += self.state.load_tightenings(rows, linearisation, points, slice(0, 6))
        return amounts
