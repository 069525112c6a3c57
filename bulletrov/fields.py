"""Field types for the input-file models: numbers, vectors and matrices with clear error messages."""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Annotated, Any, Union

import numpy as np
from pydantic import AfterValidator, AliasChoices, BaseModel, BeforeValidator, ConfigDict, Field, ValidationError

from bulletrov.errors import ConfigError, excerpt

#: seeds (``simulation.seed``, ``batch --seeds``) are whole numbers 0 <= seed < SEED_END: any of them
#: fits a signed 64-bit integer (numpy's int64, JSON readers, ROS parameters)
SEED_END = 2**63


def seed_problem(seed: int) -> str | None:
    """Why ``seed`` is not a seed (see :data:`SEED_END`), or None."""
    if not 0 <= seed < SEED_END:
        return f"a seed is a whole number from 0 to 2^63 - 1 ({SEED_END - 1}), got {excerpt(seed)}"
    return None


def _seed(seed: int) -> int:
    problem = seed_problem(seed)
    if problem:
        raise ValueError(problem)
    return seed


def _number(x: Any) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise ValueError(f"expected a number, got {excerpt(x)}")
    if not math.isfinite(float(x)):
        raise ValueError(f"expected a finite number, got {excerpt(x)}")
    return float(x)


def _vector(n: int | None) -> Any:
    def check(x: Any) -> list[float]:
        if not isinstance(x, (list, tuple)):
            raise ValueError(f"expected a list of {n if n else 'some'} numbers, got {excerpt(x)}")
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
Positive = Annotated[Number, Field(gt=0)]  #: a number > 0 ("must be positive, got 0")
NonNegative = Annotated[Number, Field(ge=0)]  #: a number >= 0 ("must not be negative, got -1")
Seed = Annotated[int, AfterValidator(_seed)]
Vec2 = Annotated[list[float], _vector(2)]
Vec3 = Annotated[list[float], _vector(3)]
Vec4 = Annotated[list[float], _vector(4)]
Vec6 = Annotated[list[float], _vector(6)]
VecN = Annotated[list[float], _vector(None)]
Mat3 = Annotated[list[list[float]], _matrix(3, 3)]
Mat6 = Annotated[list[list[float]], BeforeValidator(_diag_or_matrix6)]
Mat6xN = Annotated[list[list[float]], _matrix(6, None)]
ScalarOrVec = Annotated[Union[float, list[float]], BeforeValidator(_scalar_or_vector)]


def _each(check: Any, message: str) -> Any:
    """A validator of a number or of each number of a list."""
    def each(x: float | list[float]) -> float | list[float]:
        if not all(check(v) for v in (x if isinstance(x, list) else [x])):
            raise ValueError(message)
        return x

    return AfterValidator(each)


PositiveScalarOrVec = Annotated[ScalarOrVec, _each(lambda v: v > 0, "must be positive")]
NonNegativeScalarOrVec = Annotated[ScalarOrVec, _each(lambda v: v >= 0, "must not be negative")]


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


#: location segments pydantic adds for unions, tagged unions, validator functions and model classes
_INTERNAL_SEGMENT = re.compile(
    r"[\[\](),]|^function-|^(?:str|int|float|bool|none|bytes|list|dict|tuple|set|frozenset|any|union|"
    r"tagged-union|nullable|literal|enum|json-or-python|lax-or-strict|chain|definition-ref|is-instance|"
    r"model|model-fields|dataclass|typed-dict)$|^[A-Z][A-Za-z0-9_]*$")
_NO_DATA = object()


def user_key_path(loc: tuple[Any, ...] | list[Any], data: Any = _NO_DATA) -> list[str]:
    """The user's key path of a pydantic error location, without pydantic's own segments.

    Pydantic puts markers for union members (``str``, ``dict[str,any]``, ``MountConfig``), validator
    functions (``function-after[_check(), NoiseSpec]``) and tags into ``loc``. With the validated
    input ``data``, a segment is the user's when it is a key (or index) of the data at that point;
    past the data (a missing key) or without it, segments that look like those markers are dropped.
    List indices are kept.
    """
    out: list[str] = []
    node = data
    for seg in loc:
        if isinstance(node, dict) and seg in node:
            node = node[seg]
        elif isinstance(node, (list, tuple)) and isinstance(seg, int) and 0 <= seg < len(node):
            node = node[seg]
        elif isinstance(seg, str) and _INTERNAL_SEGMENT.search(seg):
            continue
        else:
            node = _NO_DATA
        out.append(str(seg))
    return out


def types_at(ann: Any, parts: list[str]) -> list[Any]:
    """The types a value at the dotted path ``parts`` below a field of type ``ann`` may have (every
    member of a union; list items by index; a key by any of its names; a free-form mapping takes any
    key, as ``Any``); empty where there is no such path."""
    import types
    import typing

    origin = typing.get_origin(ann)
    if origin is Union or origin is types.UnionType:
        return [t for a in typing.get_args(ann) if a is not type(None) for t in types_at(a, parts)]
    if origin is typing.Annotated:
        return types_at(typing.get_args(ann)[0], parts)
    if not parts:
        return [ann]
    if isinstance(ann, type) and issubclass(ann, BaseModel):
        field = ann.model_fields.get(parts[0]) or next(
            (f for f in ann.model_fields.values()
             if isinstance(f.validation_alias, AliasChoices) and parts[0] in f.validation_alias.choices), None)
        return types_at(field.annotation, parts[1:]) if field is not None else []
    if origin is list:
        args = typing.get_args(ann)
        return types_at(args[0] if args else Any, parts[1:]) if parts[0].isdigit() else []
    return [Any] if origin is dict or ann is Any else []


def keys_at(ann: Any, parts: list[str]) -> set[str]:
    """The keys a mapping at the dotted path ``parts`` below a field of type ``ann`` may have (empty
    where that is not a model)."""
    return {k for t in types_at(ann, parts) if isinstance(t, type) and issubclass(t, BaseModel) for k in t.model_fields}


def did_you_mean(key: str, known: set[str]) -> str:
    """`` (did you mean 'duration'?)`` for a key close to one of ``known``, else empty."""
    import difflib

    close = difflib.get_close_matches(key, sorted(known), n=1, cutoff=0.7)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _bound(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


#: pydantic's error types in the project's words ({input}: an excerpt of the value; the others: its ctx)
_MESSAGES = {
    "greater_than": "must be greater than {gt}, got {input}",
    "greater_than_equal": "must be at least {ge}, got {input}",
    "less_than": "must be less than {lt}, got {input}",
    "less_than_equal": "must be at most {le}, got {input}",
    "multiple_of": "must be a multiple of {multiple_of}, got {input}",
    "finite_number": "expected a finite number, got {input}",
    "int_type": "expected a whole number, got {input}",
    "int_parsing": "expected a whole number, got {input}",
    "int_from_float": "expected a whole number, got {input}",
    "int_parsing_size": "expected a whole number of sensible size, got {input}",
    "float_type": "expected a number, got {input}",
    "float_parsing": "expected a number, got {input}",
    "bool_type": "expected true or false, got {input}",
    "bool_parsing": "expected true or false, got {input}",
    "string_type": "expected text, got {input}",
    "string_too_short": "expected at least {min_length} characters, got {input}",
    "string_too_long": "expected at most {max_length} characters, got {input}",
    "string_pattern_mismatch": "expected text matching {pattern}, got {input}",
    "literal_error": "expected {expected}, got {input}",
    "enum": "expected {expected}, got {input}",
    "list_type": "expected a list, got {input}",
    "tuple_type": "expected a list, got {input}",
    "set_type": "expected a list, got {input}",
    "dict_type": "expected a mapping of keys, got {input}",
    "model_type": "expected a mapping of keys, got {input}",
    "model_attributes_type": "expected a mapping of keys, got {input}",
    "too_short": "expected at least {min_length} entries, got {actual_length}",
    "too_long": "expected at most {max_length} entries, got {actual_length}",
    "union_tag_invalid": "unknown {discriminator} {tag} (expected {expected_tags})",
    "union_tag_not_found": "missing required key {discriminator}",
    "none_required": "expected null, got {input}",
}


def _in_our_words(e: Any, msg: str) -> str:
    """A pydantic error message (``Input should be less than or equal to 4096``) in the project's
    words (``must be at most 4096, got 5000``); types not listed keep pydantic's text, its ``Input
    should be`` said as ``expected``."""
    ctx = e.get("ctx") or {}
    template = _MESSAGES.get(e["type"])
    if ctx.get("gt") == 0:  # the bounds of Positive and NonNegative
        template = "must be positive, got {input}"
    elif ctx.get("ge") == 0:
        template = "must not be negative, got {input}"
    if template is not None:
        fields = {k: _bound(v) for k, v in ctx.items()}
        fields["input"] = excerpt(e.get("input"))
        try:
            return template.format(**fields)
        except (KeyError, IndexError, ValueError):
            pass
    for theirs in ("Input should be ", "Input should "):
        if msg.startswith(theirs):
            return "expected " + msg[len(theirs):] + f", got {excerpt(e.get('input'))}"
    return msg


def config_error(err: ValidationError, file: Path | str, prefix: str = "", data: Any = _NO_DATA,
                 model: type[BaseModel] | None = None) -> ConfigError:
    """The first error of a pydantic ValidationError as a one-line ConfigError.

    ``data`` (the validated input) lets the key path follow the user's own keys exactly; see
    :func:`user_key_path`. With the validated ``model``, an unknown key names the closest known one.
    """
    e = err.errors()[0]
    loc = user_key_path(e["loc"], data)
    msg = e.get("msg", "invalid value")
    ctx_err = (e.get("ctx") or {}).get("error")
    if isinstance(ctx_err, KeyProblem):
        loc.append(ctx_err.key)
        msg = ctx_err.message
    elif msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
    else:
        msg = _in_our_words(e, msg)
    if e["type"] == "extra_forbidden":
        msg = "unknown key" + (did_you_mean(loc[-1], keys_at(model, loc[:-1])) if model is not None and loc else "")
    elif e["type"] == "missing":
        msg = "missing required key"
    key = ".".join(([prefix] if prefix else []) + loc)
    return ConfigError(msg, file, key or None)


def steps_per_period(rate: float, dt: float, file: str | Path, key: str) -> int:
    """Physics steps of ``dt`` per period of ``rate`` [Hz] (sensors, modules, output rows); a
    ConfigError naming ``key`` unless the rate divides the physics rate into whole steps."""
    period = 1.0 / (rate * dt)
    if period < 1.0 - 1e-9 or abs(period - round(period)) > 1e-6:
        raise ConfigError(f"{rate:g} Hz does not divide the physics rate {1.0 / dt:g} Hz into whole steps",
                          file, key)
    return int(round(period))
