"""Reading user files: TOML with located syntax errors, pydantic validation as located problems,
file hashes, and atomic writes.

Every loader in the workbench goes through :func:`read_toml` and :func:`validate`, so every
file reports its problems the same way: ``file: key.path: message``, all at once.
"""

from __future__ import annotations

import hashlib
import os
import re
import tempfile
import tomllib
import types
import typing
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, TypeVar

from pydantic import BaseModel, ConfigDict, ValidationError

from workbench.errors import InputError, Problem, did_you_mean, unknown_name

M = TypeVar("M", bound=BaseModel)

#: Configuration shared by every definition model: immutable, no unknown keys, no type
#: coercion (a string is not a number), no NaN or infinity.
STRICT = ConfigDict(strict=True, extra="forbid", frozen=True, allow_inf_nan=False)


def one_of(kind: str, valid: Iterable[str]) -> Callable[[str], str]:
    """A validator for a name from a registry; unknown names list the valid ones. Use as
    ``Annotated[str, AfterValidator(one_of("integrator", INTEGRATORS))]``.

    Examples
    --------
    >>> one_of("integrator", ["arc", "rk4"])("rk5")
    Traceback (most recent call last):
    ...
    ValueError: unknown integrator 'rk5' (did you mean 'rk4'?); valid: arc, rk4
    """
    def check(value: str) -> str:
        if value not in valid:
            raise ValueError(unknown_name(kind, value, valid))
        return value

    return check


class Definition(BaseModel):
    """Base of all user-file definitions (immutable plain data, validated once)."""

    model_config = STRICT


_TOML_POS = re.compile(r"\s*\(at line (\d+), column (\d+)\)")


def read_toml(path: str | Path) -> dict[str, Any]:
    """Parse a TOML file; syntax errors become a :class:`InputError` naming line and column."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise InputError(Problem(str(path), "", "file not found")) from None
    except IsADirectoryError:
        raise InputError(Problem(str(path), "", "is a folder, expected a .toml file")) from None
    except OSError as exc:
        raise InputError(Problem(str(path), "", f"cannot read: {exc.strerror}")) from None
    return parse_toml(raw, str(path))


def parse_toml(raw: bytes | str, source: str) -> dict[str, Any]:
    """Parse TOML text; see :func:`read_toml`."""
    if isinstance(raw, bytes):
        if b"\x00" in raw:
            raise InputError(Problem(source, "", "is a binary file, not TOML text"))
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise InputError(Problem(source, "", f"is not UTF-8 text (byte {exc.start})")) from None
    else:
        text = raw
    try:
        return tomllib.loads(text)
    except RecursionError:
        raise InputError(Problem(source, "", "TOML nested too deeply to read")) from None
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc)
        m = _TOML_POS.search(msg)
        where = f"line {m.group(1)}, column {m.group(2)}" if m else ""
        raise InputError(Problem(source, where, f"TOML syntax error: {_TOML_POS.sub('', msg)}")) from None


def _dotted(loc: tuple[Any, ...]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


def _unwrap(tp: Any) -> Iterator[Any]:
    """The concrete types inside Optional/Union/Annotated."""
    origin = typing.get_origin(tp)
    if origin is typing.Annotated:
        yield from _unwrap(typing.get_args(tp)[0])
    elif origin in (typing.Union, types.UnionType):
        for arg in typing.get_args(tp):
            yield from _unwrap(arg)
    else:
        yield tp


def _tag_of(model: type[BaseModel], part: str) -> bool:
    """Whether ``part`` is ``model``'s discriminator tag (a ``Literal`` field named ``name``)."""
    field = model.model_fields.get("name")
    return field is not None and typing.get_origin(field.annotation) is typing.Literal and part in typing.get_args(field.annotation)


def _resolve(model: type[BaseModel], loc: tuple[Any, ...]) -> tuple[tuple[Any, ...], list[str]]:
    """Walk ``loc`` through the model's types: drop pydantic's internal parts (union tags,
    validator names) and return the cleaned location with the field names valid at its end."""
    current: list[Any] = [model]
    clean: list[Any] = []
    for part in loc:
        if isinstance(part, str) and ("[" in part or part.startswith("function-")):
            continue
        models = [t for tp in current for t in _unwrap(tp) if isinstance(t, type) and issubclass(t, BaseModel)]
        tagged = [m for m in models if isinstance(part, str) and _tag_of(m, part) and part not in m.model_fields]
        if tagged and len(models) > 1:
            current = tagged
            continue
        nxt: list[Any] = []
        for tp in current:
            for t in _unwrap(tp):
                origin = typing.get_origin(t)
                if isinstance(t, type) and issubclass(t, BaseModel):
                    field = t.model_fields.get(str(part))
                    if field is not None:
                        nxt.append(field.annotation)
                elif origin in (dict, typing.Mapping):
                    nxt.append(typing.get_args(t)[1])
                elif origin in (list, tuple) and typing.get_args(t):
                    nxt.append(typing.get_args(t)[0])
        clean.append(part)
        current = nxt
    names = [f.alias or n for tp in current for t in _unwrap(tp)
             if isinstance(t, type) and issubclass(t, BaseModel) for n, f in t.model_fields.items()]
    return tuple(clean), names


_PLAIN = {
    "greater_than": "must be > {gt}", "greater_than_equal": "must be >= {ge}",
    "less_than": "must be < {lt}", "less_than_equal": "must be <= {le}",
    "float_type": "must be a number", "int_type": "must be an integer", "bool_type": "must be true or false",
    "string_type": "must be a string", "list_type": "must be an array", "dict_type": "must be a table",
    "model_type": "must be a table", "finite_number": "must be a finite number (not NaN or infinity)",
    "too_short": "needs {min_length} item(s), got {actual_length}", "too_long": "takes at most {max_length} item(s), got {actual_length}",
    "literal_error": "must be one of {expected}",
}


def _message(model: type[BaseModel], err: dict[str, Any]) -> tuple[str, str]:
    loc, names = _resolve(model, tuple(err["loc"]))
    typ = err["type"]
    ctx = err.get("ctx") or {}
    if typ == "extra_forbidden":
        key = str(loc[-1])
        _, siblings = _resolve(model, loc[:-1])
        return _dotted(loc), f"unknown key '{key}'{did_you_mean(key, siblings)}"
    if typ == "missing":
        return _dotted(loc), "required key is missing"
    if typ == "union_tag_invalid":
        tags = [t.strip(" '") for t in str(ctx.get("expected_tags", "")).split(",")]
        key = str(ctx.get("discriminator", "name")).strip("'")
        kind = str(loc[-1]) if loc and isinstance(loc[-1], str) else key  # an item of a list is named by its key
        return _dotted(loc + (key,)), unknown_name(kind, str(ctx.get("tag")), tags)
    if typ == "union_tag_not_found":
        return _dotted(loc + (ctx.get("discriminator", "name").strip("'"),)), "required key is missing"
    if typ in _PLAIN:
        try:
            msg = _PLAIN[typ].format(**ctx)
        except (KeyError, IndexError):
            msg = err["msg"]
    else:
        msg = err["msg"]
        if msg.startswith("Value error, "):
            msg = msg[len("Value error, "):]
    if typ not in ("value_error", "assertion_error", "too_short", "too_long") and "input" in err \
            and not isinstance(err["input"], (dict, list)):
        msg = f"{msg}, got {err['input']!r}"
    return _dotted(loc), msg


def validate(model: type[M], data: Any, source: str, context: dict[str, Any] | None = None) -> M:
    """Validate ``data`` against ``model``; every problem becomes one located line.

    Examples
    --------
    >>> class S(Definition):
    ...     ts: float
    >>> validate(S, {"tss": 0.1}, "a.toml")
    Traceback (most recent call last):
    ...
    workbench.errors.InputError: a.toml: ts: required key is missing
    a.toml: tss: unknown key 'tss' (did you mean 'ts'?)
    """
    try:
        return model.model_validate(data, context=context)
    except ValidationError as exc:
        problems = []
        for err in exc.errors():
            where, msg = _message(model, dict(err))
            problems.append(Problem(source, where, msg))
        raise InputError(problems) from None


def load(model: type[M], path: str | Path, context: dict[str, Any] | None = None) -> M:
    """Read a TOML file and validate it as ``model``."""
    return validate(model, read_toml(path), str(path), context)


def sha256_file(path: str | Path) -> str:
    """Hex SHA-256 of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def sha256_text(text: str | bytes) -> str:
    """Hex SHA-256 of a string (UTF-8) or bytes.

    Examples
    --------
    >>> sha256_text("abc")[:12]
    'ba7816bf8f01'
    """
    return hashlib.sha256(text.encode() if isinstance(text, str) else text).hexdigest()


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _umask()


def write_atomic(path: str | Path, write: Callable[[Any], None], mode: str = "w") -> None:
    """Write a file through ``write(handle)`` into a temporary file, then rename it into place.

    A failure part-way leaves the previous file (or none) where it was, never a half file.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.chmod(tmp, 0o666 & ~_UMASK)   # mkstemp makes 0600 files; outputs get the usual permissions
    try:
        handle = os.fdopen(fd, mode) if "b" in mode else os.fdopen(fd, mode, newline="", encoding="utf-8")
        with handle as fh:
            write(fh)
        os.replace(tmp, path)
    except OSError as exc:   # a full disk while writing names no file by itself: name the target
        Path(tmp).unlink(missing_ok=True)
        if exc.filename is None or str(exc.filename) == tmp:
            raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from None
        raise
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write text atomically (see :func:`write_atomic`)."""
    write_atomic(path, lambda fh: fh.write(text))


def check_writable_dir(path: str | Path, source: str = "argument --out") -> Path:
    """Fail early with a located problem if ``path`` cannot be created or written.

    Nothing is left behind: the check creates and removes a temporary file in the nearest folder
    that exists (``os.access`` alone says yes to root everywhere, even on ``/proc``)."""
    path = Path(path)
    probe = path
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise InputError(Problem(source, "", f"'{path}': '{probe}' exists and is not a folder"))
    try:
        with tempfile.TemporaryFile(dir=probe):
            pass
    except OSError as exc:
        raise InputError(Problem(source, "", f"'{path}' is not writable: {exc.strerror or exc}")) from None
    return path
