"""Reading a pendulum parameter file (``slosh-cosim fit`` output, or hand-written): the one
reader behind ``fluid.params_file``, ``observer.model_params_files`` and ``observe --config``.

A parameter file is a YAML mapping, either the parameters themselves,
``{kind: dmtp, fill: 0.5, params: {...}}``, or a model family over fill
``{kind: dmtp, family: {...}}`` (:mod:`cosim.pendulum.family`: evaluated at the caller's fill,
inside its fitted range). When the file says its ``kind`` or ``fill`` and the caller says what
it needs, they must agree (``linear-sp`` takes an ``sp`` fit).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from cosim.common.errors import SloshCosimError
from cosim.common.yamlio import load_yaml


class ParamsFileError(SloshCosimError):
    """A parameter file that cannot be used; ``reason`` says why (never the file's content)."""

    def __init__(self, where: str, reason: str) -> None:
        super().__init__(f"{where}: {reason}")
        self.where = where
        self.reason = reason


def read_params_file(path: Path, where: str, kind: str | None = None, fill: float | None = None) -> dict[str, Any]:
    """The parameter values (``params:`` if present, else the whole mapping, without ``kind`` /
    ``fill``) of the file at ``path``; ``where`` names the scenario field in errors. With
    ``kind`` / ``fill``: a file fitted for another kind or fill is a :class:`ParamsFileError`."""
    if not path.is_file():
        raise ParamsFileError(where, f"{path} does not exist (no such file)")
    try:
        doc = load_yaml(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeError, yaml.YAMLError) as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}" if mark is not None else ""
        raise ParamsFileError(where, f"{path}: not a readable YAML parameter file ({type(exc).__name__}{at})") from None
    if not isinstance(doc, dict):
        raise ParamsFileError(where, f"{path} is not a mapping of parameters")
    if kind is not None and "kind" in doc and doc["kind"] not in {kind, "sp" if kind == "linear-sp" else kind}:
        raise ParamsFileError(where, f"{path} holds {doc['kind']} parameters, not {kind}")
    if "family" in doc:
        return _family_values(path, where, doc, fill)
    if fill is not None and "fill" in doc:
        if not isinstance(doc["fill"], (int, float)):
            raise ParamsFileError(where, f"{path}: its fill {doc['fill']!r} is not a number")
        if abs(float(doc["fill"]) - fill) > 1e-6:
            raise ParamsFileError(where, f"{path} was fitted at fill {doc['fill']}, the scenario's fill is {fill:g}")
    values = doc.get("params", doc)
    if not isinstance(values, dict):
        raise ParamsFileError(where, f"{path}: its params are not a mapping")
    return {k: v for k, v in values.items() if k not in ("kind", "fill")}


def _family_values(path: Path, where: str, doc: dict[str, Any], fill: float | None) -> dict[str, Any]:
    from cosim.common.errors import ParameterError
    from cosim.pendulum.family import COORDINATES, family_params

    kind = doc.get("kind")
    if kind not in COORDINATES:
        raise ParamsFileError(where, f"{path}: a model family needs its kind, one of {sorted(COORDINATES)}; "
                                     f"got {kind!r}")
    if fill is None:
        raise ParamsFileError(where, f"{path} is a model family over fill: it needs the scenario's fill")
    if not isinstance(doc["family"], dict):
        raise ParamsFileError(where, f"{path}: its family is not a mapping")
    try:
        params = family_params(kind, doc["family"], fill, str(path))
    except ParameterError as exc:
        raise ParamsFileError(where, str(exc)) from None
    return {k: v for k, v in params.as_dict().items() if v is not None}
