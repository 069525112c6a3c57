"""Field types for the input-file models: numbers, vectors and matrices with clear error messages."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Union

import numpy as np
from pydantic import BaseModel, BeforeValidator, ConfigDict, ValidationError

from bulletrov.errors import ConfigError

def _number(x: Any) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise ValueError(f"expected a number, got {x!r}")
    if not math.isfinite(float(x)):
        raise ValueError(f"expected a finite number, got {x!r}")
    return float(x)


def _vector(n: int | None) -> Any:
    def check(x: Any) -> list[float]:
        if not isinstance(x, (list, tuple)):
            raise ValueError(f"expected a list of {n if n else 'some'} numbers, got {x!r}")
        if n is not None and len(x) != n:
            raise ValueError(f"expected {n} numbers, got {len(x)}")
        return [_number(v) for v in x]

    return BeforeValidator(check)


def _matrix(rows: int, cols: int | None) -> Any:
    def check(x: Any) -> list[list[float]]:
        what = f"a {rows}x{cols if cols else 'N'} matrix (list of {rows} rows)"
        if not isinstance(x, (list, tuple)) or len(x) != rows:
            raise ValueError(f"expected {what}")
        out = []
        for row in x:
            if not isinstance(row, (list, tuple)):
                raise ValueError(f"expected {what}")
            out.append([_number(v) for v in row])
        widths = {len(r) for r in out}
        if len(widths) != 1 or (cols is not None and widths != {cols}) or widths == {0}:
            raise ValueError(f"expected {what}, got rows of lengths {sorted(widths)}")
        return out

    return BeforeValidator(check)


def _diag_or_matrix6(x: Any) -> list[list[float]]:
    """A 6-list (the diagonal) or a 6x6 matrix, returned as a 6x6 matrix."""
    if isinstance(x, (list, tuple)) and len(x) == 6 and all(not isinstance(v, (list, tuple)) for v in x):
        d = [_number(v) for v in x]
        return [[d[i] if i == j else 0.0 for j in range(6)] for i in range(6)]
    if isinstance(x, (list, tuple)) and len(x) == 6 and all(isinstance(r, (list, tuple)) and len(r) == 6 for r in x):
        return [[_number(v) for v in r] for r in x]
    raise ValueError("expected 6 numbers (the diagonal) or a 6x6 matrix")


def _scalar_or_vector(x: Any) -> float | list[float]:
    if isinstance(x, (list, tuple)):
        return [_number(v) for v in x]
    return _number(x)


Number = Annotated[float, BeforeValidator(_number)]
Vec3 = Annotated[list[float], _vector(3)]
Vec6 = Annotated[list[float], _vector(6)]
VecN = Annotated[list[float], _vector(None)]
Mat3 = Annotated[list[list[float]], _matrix(3, 3)]
Mat6 = Annotated[list[list[float]], BeforeValidator(_diag_or_matrix6)]
Mat6xN = Annotated[list[list[float]], _matrix(6, None)]
ScalarOrVec = Annotated[Union[float, list[float]], BeforeValidator(_scalar_or_vector)]
Cubic = Annotated[list[float], _vector(4)]


class Strict(BaseModel):
    """Base of every file model: unknown keys are errors."""

    model_config = ConfigDict(extra="forbid", frozen=False, validate_default=True)


def positive_definite(m: np.ndarray) -> bool:
    try:
        np.linalg.cholesky(0.5 * (m + m.T))
    except np.linalg.LinAlgError:
        return False
    return True


class KeyProblem(ValueError):
    """Raised inside validators to point at a specific key of the model being validated."""

    def __init__(self, key: str, message: str) -> None:
        super().__init__(message)
        self.key = key
        self.message = message


def config_error(err: ValidationError, file: Path | str, prefix: str = "") -> ConfigError:
    """The first error of a pydantic ValidationError as a one-line ConfigError."""
    e = err.errors()[0]
    loc = [str(p) for p in e["loc"]]
    # Drop union-branch markers pydantic inserts (e.g. 'str', 'dict[str,any]', 'function-after[...]').
    loc = [p for p in loc if not (p.startswith("function-") or p in ("str", "dict[str,any]"))]
    msg = e.get("msg", "invalid value")
    ctx_err = (e.get("ctx") or {}).get("error")
    if isinstance(ctx_err, KeyProblem):
        loc.append(ctx_err.key)
        msg = ctx_err.message
    elif msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
    if e["type"] == "extra_forbidden":
        msg = "unknown key"
    elif e["type"] == "missing":
        msg = "missing required key"
    key = ".".join(([prefix] if prefix else []) + loc)
    return ConfigError(msg, file, key or None)
