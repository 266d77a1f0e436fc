"""The errors of the hexaslide service as exceptions.

Every call raises a subclass of :class:`HexaslideError`; the class follows the service's error
class (README, "Errors"), read from the gRPC status code and its ``google.rpc`` details.
"""

from __future__ import annotations

import json
import re
from typing import Any, Optional

import grpc
from google.rpc import error_details_pb2
from grpc_status import rpc_status


class HexaslideError(Exception):
    """An error answered by the service (or the transport).

    Attributes:
        message: the service's text, ``FIELD: MESSAGE`` (the HTTP problem's ``detail``).
        field: the path of the offending request field (``samples[3].pose``), or ``None``.
        code: the gRPC status code.
        details: the structured detail (JSON) where the service gives some, else ``None``.
    """

    def __init__(
        self,
        message: str,
        *,
        field: Optional[str] = None,
        code: Optional[grpc.StatusCode] = None,
        details: Any = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.field = field
        self.code = code
        self.details = details


class InvalidInput(HexaslideError):
    """The request is malformed or a value is out of its domain (INVALID_ARGUMENT, HTTP 400)."""


class NotFound(HexaslideError):
    """An unknown robot (NOT_FOUND, HTTP 404)."""


class Infeasible(HexaslideError):
    """Well-formed, but the machine cannot do it (FAILED_PRECONDITION, HTTP 422).

    ``violations`` lists the broken limits of a rejected plan (dicts with ``kind``, ``leg``,
    ``first_time``, ``worst_time``, ``worst_value``, ``limit``); empty otherwise.
    """

    @property
    def violations(self) -> list:
        return self.details if isinstance(self.details, list) else []


class SelfLocking(Infeasible):
    """The joints lock under friction: no consistent joint friction exists.

    ``scale`` is the fraction of the Coulomb coefficients up to which a consistent friction
    exists, ``joints`` the ``(leg, joint)`` pairs involved (legs 0-based). For a plan the
    ``violations`` are of kind ``self_locking`` at the instant of the lock.
    """

    @property
    def scale(self) -> Optional[float]:
        if isinstance(self.details, dict):
            return self.details.get("scale")
        v = self.violations
        return v[0].get("worst_value") if v else None

    @property
    def joints(self) -> list:
        if isinstance(self.details, dict):
            return [(j["leg"], j["joint"]) for j in self.details.get("joints", [])]
        return [(v["leg"], j) for v in self.violations for j in v.get("joints", [])]


class TooLarge(HexaslideError):
    """The message or the sample count is over the server's limit (RESOURCE_EXHAUSTED, 413)."""


class Overloaded(HexaslideError):
    """The server is at its limit of admitted requests; retry later (RESOURCE_EXHAUSTED, 503)."""


class RateLimited(Overloaded):
    """Over the rate limit of this token or address; ``retry_after`` (s) says when to retry."""

    def __init__(self, message: str, *, retry_after: Optional[float] = None, **kw: Any) -> None:
        super().__init__(message, **kw)
        self.retry_after = retry_after


class Timeout(HexaslideError):
    """The server's time budget or the call's timeout ran out (DEADLINE_EXCEEDED, 504)."""


class Unauthenticated(HexaslideError):
    """No token, or one the server does not know (UNAUTHENTICATED, 401)."""


class PermissionDenied(HexaslideError):
    """The token lacks the scope the call needs (PERMISSION_DENIED, 403)."""


class Unavailable(HexaslideError):
    """The service cannot be reached (UNAVAILABLE): not running, wrong address, TLS mismatch."""


class NotGrpc(Unavailable):
    """The target answered, but not in gRPC: most often the HTTP/JSON listener (port 8080 by
    default) given where the gRPC listener (port 50051 by default) belongs."""

    HINT = (
        "this client speaks gRPC: give the gRPC listener's address (`grpc` in the server's "
        "configuration, default port 50051) as HOST:PORT, http://HOST:PORT (cleartext) or "
        "https://HOST:PORT (TLS); the HTTP/JSON listener (`http`, default port 8080) is for "
        "curl and the page"
    )

    @classmethod
    def at(cls, target: str, err: "NotGrpc") -> "NotGrpc":
        """The same error, naming the target."""
        return cls(f"{target} did not answer in gRPC ({err.answer}); {cls.HINT}", code=err.code, field="target",
                   answer=err.answer)

    def __init__(self, message: str, *, answer: str = "", **kw):
        super().__init__(message, **kw)
        self.answer = answer


#: How grpc-core reports an answer that is HTTP but not gRPC (a server without the gRPC
#: service at that port, an HTTP/1 server).
_NOT_GRPC = re.compile(r"Received http2 header with status: \d+|http1\.x server|HTTP/1\.[01]|Bad HTTP/2 connection preface",
                       re.IGNORECASE)


_BY_CODE = {
    grpc.StatusCode.INVALID_ARGUMENT: InvalidInput,
    grpc.StatusCode.NOT_FOUND: NotFound,
    grpc.StatusCode.FAILED_PRECONDITION: Infeasible,
    grpc.StatusCode.DEADLINE_EXCEEDED: Timeout,
    grpc.StatusCode.UNAUTHENTICATED: Unauthenticated,
    grpc.StatusCode.PERMISSION_DENIED: PermissionDenied,
    grpc.StatusCode.UNAVAILABLE: Unavailable,
}


def from_rpc_error(e: grpc.RpcError) -> HexaslideError:
    """The exception for a failed call."""
    code = e.code()
    message = e.details() or ""
    field = None
    details = None
    reason = None
    retry_after = None
    status = rpc_status.from_call(e)
    if status is not None:
        for any_ in status.details:
            if any_.Is(error_details_pb2.BadRequest.DESCRIPTOR):
                bad = error_details_pb2.BadRequest()
                any_.Unpack(bad)
                if bad.field_violations:
                    field = bad.field_violations[0].field
            elif any_.Is(error_details_pb2.ErrorInfo.DESCRIPTOR):
                info = error_details_pb2.ErrorInfo()
                any_.Unpack(info)
                reason = info.reason
                if "details" in info.metadata:
                    details = json.loads(info.metadata["details"])
            elif any_.Is(error_details_pb2.RetryInfo.DESCRIPTOR):
                retry = error_details_pb2.RetryInfo()
                any_.Unpack(retry)
                retry_after = retry.retry_delay.seconds + retry.retry_delay.nanos * 1e-9
    kw = {"field": field, "code": code, "details": details}
    m = _NOT_GRPC.search(message)
    if m and status is None:
        return NotGrpc(f"the server did not answer in gRPC ({m.group(0)}); {NotGrpc.HINT}", answer=m.group(0),
                       code=code, field="target")
    if code == grpc.StatusCode.RESOURCE_EXHAUSTED:
        if retry_after is not None:
            return RateLimited(message, retry_after=retry_after, **kw)
        if reason == "OVERLOADED" or "limit of admitted requests" in message:
            return Overloaded(message, **kw)
        return TooLarge(message, **kw)
    if code == grpc.StatusCode.FAILED_PRECONDITION and reason == "SELF_LOCKING":
        return SelfLocking(message, **kw)
    return _BY_CODE.get(code, HexaslideError)(message, **kw)
