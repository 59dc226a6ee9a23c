"""The solver registry: every solver :func:`arm_ik.solve` can run, listed in one place.

Each entry maps the name :func:`~arm_ik.solve.solve` takes as ``method`` to the solver function
and a one-line description; the order is the order sweeps and the CLI use. Following
``solve(arm, targets, method="dls")`` from the code: :func:`arm_ik.solve.solver_spec` looks the
name up in :data:`SOLVERS` below, and the entry names the function. Users add their own with
:func:`register_solver`.
"""

from __future__ import annotations

from collections.abc import Callable

from arm_ik.analytic.solver import solve_analytic
from arm_ik.dls import solve_dls
from arm_ik.exceptions import InvalidInputError
from arm_ik.paper.solver import solve_paper
from arm_ik.solve import SolverFunction, SolverSpec

SOLVERS: dict[str, SolverSpec] = {
    "paper": SolverSpec.of(
        "paper", solve_paper, "Al-Faiz & Al-Mashhadany (2010), steps one to five as printed"
    ),
    "analytic": SolverSpec.of(
        "analytic",
        solve_analytic,
        "exact closed form for any S-R-S arm, joint limits via the swivel angle",
    ),
    "dls": SolverSpec.of(
        "dls", solve_dls, "Pinocchio damped-least-squares CLIK (log6/Jlog6) with restarts"
    ),
}
"""Registered solvers by name."""

BUILTIN_SOLVERS = tuple(SOLVERS)
"""The solvers arm-ik ships, in registry order (the default solvers of a sweep)."""


def register_solver(name: str, description: str) -> Callable[[SolverFunction], SolverFunction]:
    """Decorator adding ``fn`` to :data:`SOLVERS` under ``name`` (its options read once, now).

    Raises:
        InvalidInputError: ``name`` is empty or one of the built-in solvers, ``description``
            is not a string, or the decorated object is not callable.
    """
    if not isinstance(name, str) or not name or name in BUILTIN_SOLVERS:
        raise InvalidInputError(
            "name", f"a new solver name (not one of {', '.join(BUILTIN_SOLVERS)})", repr(name)
        )

    if not isinstance(description, str):
        raise InvalidInputError("description", "a one-line description (str)", repr(description))

    def decorate(fn: SolverFunction) -> SolverFunction:
        if not callable(fn):
            raise InvalidInputError("fn", "a solver function", repr(fn))
        SOLVERS[name] = SolverSpec.of(name, fn, description)
        return fn

    return decorate
