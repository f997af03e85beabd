"""Simulated execution of a plan (paper Sec. 6): drives, Ruckig picks, eye-in-hand replanning.

:mod:`~tableclear.execution.motion` (base drives and arm legs as functions of time),
:mod:`~tableclear.execution.replan` (an object's actions and blockers at a refined pose, the
remaining problem from the current base), :mod:`~tableclear.execution.contacts` (the executed
legs against the true scene), :mod:`~tableclear.execution.records` (parameters and records),
:mod:`~tableclear.execution.tray` (the tray's load and the drop-off trips),
:mod:`~tableclear.execution.timeline` (the sampled states), :mod:`~tableclear.execution.simulate`
(the executor) and
:mod:`~tableclear.execution.animate` (top-down GIF of an execution).
"""

from tableclear.execution.contacts import ContactChecker, ExecutedLeg, pick_legs
from tableclear.execution.motion import (
    ArmLeg,
    BaseDrive,
    Primitive,
    arm_leg,
    base_drive,
    planned_drive,
    trapezoid_distance,
)
from tableclear.execution.records import (
    AttemptRecord,
    Contact,
    DriveRecord,
    DropoffRecord,
    ExecutionParams,
    ExecutionResult,
    ReplanRecord,
    Sample,
    StepRecord,
)
from tableclear.execution.remaining import RemainingProblem, remaining_problem, sequence_cost
from tableclear.execution.replan import ObjectActions, actions_from_costs, refine_actions
from tableclear.execution.simulate import execute, match_truth
from tableclear.execution.tray import NavGraph, Tray

__all__ = [
    "ArmLeg",
    "AttemptRecord",
    "BaseDrive",
    "Contact",
    "ContactChecker",
    "DriveRecord",
    "DropoffRecord",
    "ExecutedLeg",
    "ExecutionParams",
    "ExecutionResult",
    "NavGraph",
    "ObjectActions",
    "Primitive",
    "RemainingProblem",
    "ReplanRecord",
    "Sample",
    "StepRecord",
    "Tray",
    "actions_from_costs",
    "arm_leg",
    "base_drive",
    "execute",
    "match_truth",
    "pick_legs",
    "planned_drive",
    "refine_actions",
    "remaining_problem",
    "sequence_cost",
    "trapezoid_distance",
]
