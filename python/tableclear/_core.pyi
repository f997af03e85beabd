"""Type stubs of the native extension ``tableclear._core`` (Rust, see ``src/``)."""

from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

__version__: str
MAX_IK_SOLUTIONS: int

def ur_fk(dh: npt.NDArray[np.float64], q: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """Flange poses (N, 4, 4) in the DH base frame for joint vectors (N, 6)."""

def ur_ik(
    dh: npt.NDArray[np.float64],
    targets: npt.NDArray[np.float64],
    lower: npt.NDArray[np.float64],
    upper: npt.NDArray[np.float64],
    tol: float = 1e-9,
    q6_free: float = 0.0,
    isa: str | None = None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.bool_]]:
    """All IK branches (N, 8, 6) and their validity (N, 8) for flange poses (N, 4, 4).

    ``isa`` names the vector unit (one of ``ik_isas()``); every one gives the same bits.
    """

def ur_ik_into(
    dh: npt.NDArray[np.float64],
    targets: npt.NDArray[np.float64],
    lower: npt.NDArray[np.float64],
    upper: npt.NDArray[np.float64],
    q_out: npt.NDArray[np.float64],
    valid_out: npt.NDArray[np.bool_],
    tol: float = 1e-9,
    q6_free: float = 0.0,
    isa: str | None = None,
) -> None:
    """``ur_ik`` into caller-owned C-contiguous outputs (N, 8, 6) and (N, 8)."""

def ik_isas() -> list[str]:
    """Vector instruction sets the batch IK can use on this CPU, widest (the default) first."""

# -- sequencer (src/solver) ----------------------------------------------------------------

DP_MAX_OBJECTS: int

class SolverProblem:
    """A validated sequencing problem on the Rust side."""

    def __init__(
        self,
        num_objects: int,
        start_nav: npt.NDArray[np.float64],
        nav: npt.NDArray[np.float64],
        end_nav: npt.NDArray[np.float64] | None,
        action_object: npt.NDArray[np.int64],
        action_base: npt.NDArray[np.int64],
        action_cost: npt.NDArray[np.float64],
        blockers_indptr: npt.NDArray[np.int64] | None = None,
        blockers_indices: npt.NDArray[np.int64] | None = None,
        capacity: int | None = None,
        action_load: npt.NDArray[np.int64] | None = None,
        dropoff_start_nav: npt.NDArray[np.float64] | None = None,
        dropoff_to_nav: npt.NDArray[np.float64] | None = None,
        dropoff_from_nav: npt.NDArray[np.float64] | None = None,
        dropoff_unload: npt.NDArray[np.float64] | None = None,
    ) -> None:
        """Action i's blockers are ``blockers_indices[blockers_indptr[i]:blockers_indptr[i+1]]``.

        ``capacity`` (None = unlimited) and ``action_load`` (default 1 each) describe the
        tray; the four ``dropoff_*`` arrays (all or none; ``to``/``from`` of shape (D, K))
        the drop-offs. With drop-offs, ``end_nav`` must be None.
        """
    @property
    def num_objects(self) -> int: ...
    @property
    def num_bases(self) -> int: ...
    @property
    def capacity(self) -> int | None: ...
    @property
    def num_dropoffs(self) -> int: ...
    def clearable(self) -> list[int]:
        """Objects some plan can grasp (the clearable closure of the blockers), ascending."""
    def evaluate(self, sequence: list[int]) -> float:
        """Cost of a sequence of action indices (drop-off visits placed optimally);
        ValueError unless it is a plan."""
    def place_dropoffs(self, sequence: list[int]) -> tuple[float, list[list[int]]]:
        """The cost of a sequence and its optimal visits ``[[after, dropoff], ...]``."""
    def evaluate_with(self, sequence: list[int], unloads: list[tuple[int, int]]) -> float:
        """Cost with explicit visits ``(after, dropoff)``; ValueError unless valid."""

# Each solver returns {"sequence": [action index, ...], "unloads": [[after, dropoff], ...],
# "cost": float, "optimal": bool, "lower_bound": float, "stats": {...}}; a visit is made
# after `after` grasps (the final one, with drop-offs, after all of them).
def solve_dp(
    problem: SolverProblem,
    time_limit: float | None = None,
    memory_budget: int = 8589934592,
    cutoff: float | None = None,
    local_rounds: int = 100,
    dominance: bool | None = None,
    subset_bound: bool = False,
    sparse: bool = True,
    base_dominance: bool | None = None,
) -> dict[str, Any]:
    """Exact DP over (grasped set, base); ValueError when over the memory budget or when
    some object cannot be cleared (its blockers can never all be grasped). ``sparse=False``
    relaxes whole rows instead of only the bases the next grasp can use (same result);
    ``base_dominance`` forces the removal of dominated bases on or off (None: by size)."""

def solve_heuristic(problem: SolverProblem) -> dict[str, Any]:
    """The paper's greedy baseline."""

def solve_local(problem: SolverProblem) -> dict[str, Any]:
    """The baseline improved by local search."""

def solve_meta(
    problem: SolverProblem,
    time_limit: float | None = None,
    seed: int = 0,
    threads: int = 0,
    generations: int | None = None,
    progress: Callable[[float, float, float], object] | None = None,
    cyclic: bool = False,
    stall: int | None = None,
) -> dict[str, Any]:
    """The memetic metaheuristic: best plan by the time limit (or when it stalls).

    ``threads=0`` uses every core (one island each); ``progress(elapsed_s, best_cost,
    lower_bound)`` is called about ten times a second. ``cyclic=True`` solves the closed
    tour (start and end navigation ignored). ``stats`` adds ``generations``,
    ``restarts``, ``threads``, ``seed`` and ``best_found_s``.
    """

def solve_brute(problem: SolverProblem, max_leaves: float = 1e8) -> dict[str, Any]:
    """Exhaustive enumeration (test oracle)."""

def dp_memory_estimate(problem: SolverProblem) -> int:
    """Bytes the exact DP would allocate."""

def nav_rows(
    pieces: npt.NDArray[np.float64],
    piece_start: npt.NDArray[np.int64],
    walls: npt.NDArray[np.float64],
    nodes: npt.NDArray[np.float64],
    pts: npt.NDArray[np.float64],
    yaw: npt.NDArray[np.float64],
    dock: npt.NDArray[np.float64],
    limits: npt.NDArray[np.float64],
    rows: npt.NDArray[np.int64],
    eps: float = 1e-9,
    holonomic: bool = False,
) -> npt.NDArray[np.float64]:
    """Rows (R, K) of the base travel-time matrix between K poses around convex obstacles;
    ``holonomic`` for an omnidirectional base (no turns at corners, rotates while driving)."""

def min_plus_closure(matrix: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """Floyd-Warshall min-plus closure of a square matrix (a new array)."""

def capsules_clear(
    dh: npt.NDArray[np.float64],
    samples: npt.NDArray[np.float64],
    t_table_arm: npt.NDArray[np.float64],
    t_base_arm: npt.NDArray[np.float64],
    caps: npt.NDArray[np.float64],
    vs_base: npt.NDArray[np.bool_],
    table_lo: npt.NDArray[np.float64],
    table_hi: npt.NDArray[np.float64],
    base_lo: npt.NDArray[np.float64],
    base_hi: npt.NDArray[np.float64],
) -> npt.NDArray[np.bool_]:
    """Whether each row of arm configurations (M, S, 6) clears the table and base boxes."""

def capsules_clear_chain(
    origins: npt.NDArray[np.float64],
    axes: npt.NDArray[np.float64],
    prismatic: npt.NDArray[np.bool_],
    tip: npt.NDArray[np.float64],
    samples: npt.NDArray[np.float64],
    t_table_arm: npt.NDArray[np.float64],
    t_base_arm: npt.NDArray[np.float64],
    caps: npt.NDArray[np.float64],
    vs_base: npt.NDArray[np.bool_],
    table_lo: npt.NDArray[np.float64],
    table_hi: npt.NDArray[np.float64],
    base_lo: npt.NDArray[np.float64],
    base_hi: npt.NDArray[np.float64],
) -> npt.NDArray[np.bool_]:
    """:func:`capsules_clear` for a serial chain of D = 6 or 7 joints (the arrays of
    :func:`chain_fk`: ``origins`` (D, 4, 4), ``axes`` (D, 3), ``prismatic`` (D,), ``tip``
    (4, 4), rigid transforms): ``samples`` (M, S, D), capsule frames in 0..=D.

    Link frames: frame 0 is the chain's base link (the arm base frame); frame i (1 <= i < D)
    is ``origins[0] J_0(q_0) ... origins[i-1] J_{i-1}(q_{i-1})`` (the child link of joint
    i - 1; J_k turns about ``axes[k]`` by q_k, or moves along it when prismatic); frame D is
    that product through joint D - 1 times ``tip`` (the flange; :func:`chain_fk`'s pose).
    ValueError naming the argument on bad shapes, D outside 6..=7, a capsule frame > D or
    non-finite samples.
    """

class CollisionRobot:
    """The robot part of the whole-motion collision checker (``src/collision/``).

    Built once per robot: ``dh`` (6,) UR DH lengths; ``caps_open`` (C, 8) capsule rows
    [frame, ax, ay, az, bx, by, bz, radius] (segment in DH frame 0..6, m) with the gripper
    open; ``caps_vs_base`` (C,) whether each capsule is checked against the mobile base's
    box; ``self_pairs`` (P, 2) capsule index pairs checked for self-collision;
    ``T_arm_basebox`` (4, 4) pose of the base box's centre in the arm's DH base frame;
    ``base_half`` (3,) its half extents. C <= 16.

    :meth:`from_chain` builds the checker of a URDF serial chain of D = 6 or 7 joints
    instead: capsule frames 0..=D are its link frames (see :func:`capsules_clear_chain`),
    the payload rides on frame D, and joint arrays have D columns where the DH robot's have 6.

    Every leg is a straight joint segment checked as a whole motion by bisection with a
    displacement bound; a (body, obstacle) pair is decided by the exact test at the segment
    ends once no point of the body moves more than ``resolution`` (m) between them. Obstacle
    frames are centre frames: boxes by half extents, cylinders about their frame's z axis.
    Releases the GIL; parallel over actions (rayon); deterministic.
    """

    def __init__(
        self,
        dh: npt.NDArray[np.float64],
        caps_open: npt.NDArray[np.float64],
        caps_vs_base: npt.NDArray[np.bool_],
        self_pairs: npt.NDArray[np.int64],
        T_arm_basebox: npt.NDArray[np.float64],
        base_half: npt.NDArray[np.float64],
    ) -> None: ...
    @staticmethod
    def from_chain(
        origins: npt.NDArray[np.float64],
        axes: npt.NDArray[np.float64],
        prismatic: npt.NDArray[np.bool_],
        tip: npt.NDArray[np.float64],
        caps_open: npt.NDArray[np.float64],
        caps_vs_base: npt.NDArray[np.bool_],
        self_pairs: npt.NDArray[np.int64],
        T_arm_basebox: npt.NDArray[np.float64],
        base_half: npt.NDArray[np.float64],
    ) -> CollisionRobot:
        """The checker of a serial chain: ``origins`` (D, 4, 4), ``axes`` (D, 3),
        ``prismatic`` (D,), ``tip`` (4, 4) as :func:`chain_fk` takes them (rigid transforms,
        D = 6 or 7); ``caps_open`` (C, 8) rows with frames in 0..=D (the link frames of
        :func:`capsules_clear_chain`); the other arguments as the constructor's, in the
        chain's base link frame. ``pick_collisions`` then takes ``home`` (D,) and (A, D)
        joint arrays, ``segments_collisions`` (S, 2, D). ValueError naming the argument on
        bad shapes, D outside 6..=7, a capsule frame > D or non-finite values.
        """
    @property
    def num_capsules(self) -> int: ...
    @property
    def num_joints(self) -> int:
        """Joints of the arm: 6 for the DH constructor, D for :meth:`from_chain`."""
    def pick_collisions(
        self,
        home: npt.NDArray[np.float64],
        T_world_arm: npt.NDArray[np.float64],
        q_pre: npt.NDArray[np.float64],
        q_grasp: npt.NDArray[np.float64],
        q_lift: npt.NDArray[np.float64],
        q_tray: npt.NDArray[np.float64],
        caps_closed: npt.NDArray[np.float64],
        skip: npt.NDArray[np.int64],
        payload_T_flange: npt.NDArray[np.float64],
        payload_half: npt.NDArray[np.float64],
        fixed_T: npt.NDArray[np.float64],
        fixed_half: npt.NDArray[np.float64],
        fixed_margin: npt.NDArray[np.float64],
        obj_T: npt.NDArray[np.float64],
        obj_kind: npt.NDArray[np.uint8],
        obj_size: npt.NDArray[np.float64],
        obj_margin: npt.NDArray[np.float64],
        resolution: float = 0.01,
        full: bool = False,
    ) -> dict[str, Any]:
        """Checks A picks: home → q_pre → q_grasp (open capsules), q_grasp → q_lift (closed),
        q_lift → q_tray (closed + payload), q_tray → home (open). With ``full``, an exclusion
        does not stop an action's check: its code is reported together with every object hit
        along the whole pick (for counting contacts).

        ``home`` (D,); ``T_world_arm`` (A, 4, 4) arm base poses; ``q_pre``, ``q_grasp``,
        ``q_lift``, ``q_tray`` (A, D) (D = :attr:`num_joints`: 6 for the DH robot);
        ``caps_closed`` (A, C, 8) closed-gripper capsules (same
        frames as open); ``skip`` (A,) grasped object index or -1; ``payload_T_flange``
        (A, 4, 4) and ``payload_half`` (A, 3) the carried box in the flange frame (all-zero
        half extents: nothing carried); ``fixed_T`` (F, 4, 4), ``fixed_half`` (F, 3),
        ``fixed_margin`` (F,) boxes in the world that exclude an action; ``obj_T`` (M, 4, 4),
        ``obj_kind`` (M,) 0 box / 1 cylinder, ``obj_size`` (M, 3) half extents or (radius,
        radius, half height), ``obj_margin`` (M,) the objects.

        Returns ``{"excluded": (A,) uint8 (0 free, 1 fixed obstacle, 2 base, 3 self),
        "hits": (A, M) bool (all False when excluded), "configs_checked": int}``.
        ValueError on bad shapes, non-finite values or non-rigid transforms.
        """
    def segments_collisions(
        self,
        T_world_arm: npt.NDArray[np.float64],
        segments: npt.NDArray[np.float64],
        mode: npt.NDArray[np.uint8],
        caps_closed: npt.NDArray[np.float64],
        payload_T_flange: npt.NDArray[np.float64],
        payload_half: npt.NDArray[np.float64],
        fixed_T: npt.NDArray[np.float64],
        fixed_half: npt.NDArray[np.float64],
        fixed_margin: npt.NDArray[np.float64],
        obj_T: npt.NDArray[np.float64],
        obj_kind: npt.NDArray[np.uint8],
        obj_size: npt.NDArray[np.float64],
        obj_margin: npt.NDArray[np.float64],
        resolution: float = 0.01,
        full: bool = False,
    ) -> dict[str, Any]:
        """Checks S straight segments ``segments`` (S, 2, D) at one arm base pose
        ``T_world_arm`` (4, 4), each with ``mode`` (S,) 0 open, 1 closed (``caps_closed``
        (C, 8)), 2 closed and carrying the box ``payload_T_flange`` (4, 4), ``payload_half``
        (3,). No object is skipped. Same obstacles, ``full`` and result keys as
        ``pick_collisions``, with S rows.
        """

# -- numerical IK of serial chains (src/kinematics/numeric/, src/python_ik.rs) -----------

def chain_fk(
    origins: npt.NDArray[np.float64],
    axes: npt.NDArray[np.float64],
    prismatic: npt.NDArray[np.bool_],
    tip: npt.NDArray[np.float64],
    lower: npt.NDArray[np.float64],
    upper: npt.NDArray[np.float64],
    q: npt.NDArray[np.float64],
) -> npt.NDArray[np.float64]:
    """Tip poses (N, 4, 4) of the chain ``origins`` (D, 4, 4), ``axes`` (D, 3),
    ``prismatic`` (D,), ``tip`` (4, 4), limits (D,) for joint vectors (N, D)."""

def numeric_ik(
    origins: npt.NDArray[np.float64],
    axes: npt.NDArray[np.float64],
    prismatic: npt.NDArray[np.bool_],
    tip: npt.NDArray[np.float64],
    lower: npt.NDArray[np.float64],
    upper: npt.NDArray[np.float64],
    targets: npt.NDArray[np.float64],
    max_solutions: int = 8,
    n_seeds: int = 48,
    max_iters: int = 20,
    tol: float = 1e-6,
    min_distance: float = 1e-3,
    warm_start: bool = True,
    redundant_joint: int = -1,
    redundant_samples: int = 8,
    table_size: int = 256,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]:
    """Distinct solutions (N, max_solutions, D) (unused slots NaN) and counts (N,) for tip
    poses (N, 4, 4) of a 6- or 7-joint chain, by Levenberg-Marquardt from deterministic
    seeds; each re-checked by FK within ``tol`` m and rad. ValueError on bad arguments."""

def numeric_ik_near(
    origins: npt.NDArray[np.float64],
    axes: npt.NDArray[np.float64],
    prismatic: npt.NDArray[np.bool_],
    tip: npt.NDArray[np.float64],
    lower: npt.NDArray[np.float64],
    upper: npt.NDArray[np.float64],
    targets: npt.NDArray[np.float64],
    seeds: npt.NDArray[np.float64],
    max_iters: int = 20,
    tol: float = 1e-6,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.bool_]]:
    """One solution per tip pose (N, 4, 4), by Levenberg-Marquardt from its own seed (N, D)
    alone (tracking a branch to a nearby pose): q (N, D) (NaN where none) and found (N,);
    each re-checked by FK within ``tol`` m and rad. ValueError on bad arguments."""
