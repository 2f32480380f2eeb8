from ._native import (
    InfeasibleError as InfeasibleError,
    Plan as Plan,
    VerificationError as VerificationError,
    __version__ as __version__,
    analyze as analyze,
    plan as plan,
    plan_many as plan_many,
    verify as verify,
)
