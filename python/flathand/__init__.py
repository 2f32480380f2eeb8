"""flathand: motion planning for robot hands with rolling contacts, by differential flatness.

Python bindings of the Rust library flathand (Kiss, Lévine & Lantos, IJRR 2002). A hand file
(docs/hand-format.md) is planned by `plan`, which returns a `Plan` whose every physics check passed:

    >>> import flathand
    >>> p = flathand.plan("hands/special_hand.toml")
    >>> p.trajectory["f3_z"].shape
    (1001,)

Functions: `plan`, `plan_many` (in parallel, the GIL released), `verify` (a plan directory from its
files alone), `analyze` (nonholonomy of a catalogue system). Errors: `ValueError` for bad input
(the one-line message names the field or the time), `FileNotFoundError` for a missing file,
`InfeasibleError` (a `ValueError`) when no admissible contact force exists, `VerificationError`
when a plan fails its own checks.
"""

from ._native import (
    InfeasibleError,
    Plan,
    VerificationError,
    __version__,
    analyze,
    plan,
    plan_many,
    verify,
)

__all__ = [
    "InfeasibleError",
    "Plan",
    "VerificationError",
    "__version__",
    "analyze",
    "plan",
    "plan_many",
    "verify",
]
