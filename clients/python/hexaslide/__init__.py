"""hexaslide: a Python client for the hexaslide motion-planning service (gRPC).

    import hexaslide
    with hexaslide.Client("127.0.0.1:50051") as c:
        e = c.evaluate([[0, 0, 0.930172230640337, 0, 0, 0]], include=[])
        print(e.force)          # (1, 6) numpy array, N

The stubs in ``hexaslide.v1`` are generated from the service's proto (``generate.py``).
"""

from .client import (
    EVALUATE_GROUPS,
    PLAN_GROUPS,
    Client,
    Evaluation,
    ForwardKinematics,
    Plan,
    Workspace,
)
from .errors import (
    HexaslideError,
    Infeasible,
    InvalidInput,
    NotFound,
    NotGrpc,
    Overloaded,
    PermissionDenied,
    RateLimited,
    SelfLocking,
    Timeout,
    TooLarge,
    Unauthenticated,
    Unavailable,
)

__version__ = "0.1.0"

__all__ = [
    "Client",
    "Evaluation",
    "Plan",
    "ForwardKinematics",
    "Workspace",
    "EVALUATE_GROUPS",
    "PLAN_GROUPS",
    "HexaslideError",
    "InvalidInput",
    "NotFound",
    "Infeasible",
    "SelfLocking",
    "TooLarge",
    "Overloaded",
    "RateLimited",
    "Timeout",
    "Unauthenticated",
    "PermissionDenied",
    "Unavailable",
    "NotGrpc",
]
