"""The project's small error hierarchy.

Every error starts its message with where the problem is (a field path, a file, a stage)
and, for bad values, what is allowed, so a user can fix the input without reading code.
"""

from __future__ import annotations

import math


class SloshCosimError(Exception):
    """Base class of all errors raised on purpose by slosh-cosim."""


class ParameterError(SloshCosimError, ValueError):
    """A physical parameter is outside its allowed range.

    Attributes:
        field: dotted path of the offending field, e.g. ``"dmtp.ap_m"``.
        value: the value given.
        allowed: human-readable allowed range, e.g. ``"0 < ap_m <= 1.24 (tank semi-axis a_m)"``.
    """

    def __init__(self, field: str, value: object, allowed: str) -> None:
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field}: got {value!r}; allowed: {allowed}")


def check_range(
    field: str,
    value: float,
    *,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
    unit: str = "",
    why: str = "",
) -> float:
    """Return ``float(value)`` if it is finite and inside the given bounds, else raise ParameterError.

    The allowed-range text is built from the bounds, e.g. ``0 < a_m`` or ``0 <= c1_1ps <= 50``.
    """
    v = float(value)
    name = field.rsplit(".", 1)[-1]
    lo = f"{gt:g} < " if gt is not None else (f"{ge:g} <= " if ge is not None else "")
    hi = f" < {lt:g}" if lt is not None else (f" <= {le:g}" if le is not None else "")
    allowed = f"{lo}{name}{hi}" + (f" [{unit}]" if unit else "") + (f" ({why})" if why else "")
    if not lo and not hi:
        allowed = "a finite number" + (f" [{unit}]" if unit else "")
    ok = math.isfinite(v)
    ok = ok and (gt is None or v > gt) and (ge is None or v >= ge)
    ok = ok and (lt is None or v < lt) and (le is None or v <= le)
    if not ok:
        raise ParameterError(field, value, allowed)
    return v


class ScenarioError(SloshCosimError):
    """One or more problems in a scenario file; ``problems`` lists (line, field, message)."""

    def __init__(self, file: str, problems: list[tuple[int | None, str, str]]) -> None:
        self.file = file
        self.problems = problems
        lines = [f"{file}:{line if line else '?'}: {loc}: {msg}" for line, loc, msg in problems]
        super().__init__("\n".join(lines))
