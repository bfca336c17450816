"""Validating user data against definition models, every problem located and all of them at once.

A user file is validated in one pass that never lets one problem hide another:

1. **Every string and key** is checked first, wherever it is: no control characters (NUL and
   the other C0/C1 codes; tab and newline are allowed in texts), at most :data:`MAX_TEXT`
   characters per string and :data:`MAX_NAME` per key. Fields that name things
   (:data:`Name`) hold at most :data:`MAX_NAME` characters.
2. **Every value on its own** (pydantic field constraints and field validators): these run for
   every field even when others fail.
3. **Checks that relate values** run on the parts that did validate. Within one table they are
   model validators; an unknown key does not hide them, because unknown keys are set aside and
   the table validated again. Across the top-level tables of a file they are the model's
   :meth:`Definition.checks`, run on every top-level table that validated.

A file may name its kind in a top-level ``kind = "scenario"`` line (:attr:`Definition.file_kind`;
see :mod:`workbench.check`); the key is accepted by every loader and must match.
"""

from __future__ import annotations

import copy
import re
import types
import typing
from typing import Any, Callable, ClassVar, Iterable, Iterator, TypeGuard, TypeVar

from pydantic import BaseModel, ConfigDict, StringConstraints, TypeAdapter, ValidationError, create_model

from workbench.errors import InputError, Problem, did_you_mean, shorten, unknown_name

M = TypeVar("M", bound=BaseModel)
_T = TypeVar("_T")

#: Configuration shared by every definition model: immutable, no unknown keys, no type
#: coercion (a string is not a number), no NaN or infinity.
STRICT = ConfigDict(strict=True, extra="forbid", frozen=True, allow_inf_nan=False)

#: Longest name, label or key [characters] (names become parts of file names and CSV cells).
MAX_NAME = 100
#: Longest string of any other kind (descriptions, notes, titles, hints, paths) [characters].
MAX_TEXT = 10_000

#: A name or label: at most :data:`MAX_NAME` characters.
Name = typing.Annotated[str, StringConstraints(max_length=MAX_NAME)]

_CONTROL = re.compile(r"[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x9f]")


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
    """Base of all user-file definitions (immutable plain data, validated once).

    A top-level definition (a whole file) sets :attr:`file_kind` and may override
    :meth:`checks` with the checks that relate its top-level tables."""

    model_config = STRICT

    #: The kind a file of this model names in ``kind = "..."`` ("" for parts of files).
    file_kind: ClassVar[str] = ""

    @classmethod
    def checks(cls, parts: dict[str, Any], source: str, context: dict[str, Any]) -> list[Problem]:
        """Problems relating the values in ``parts`` (the top-level fields; at any depth a value
        that did not validate is ``None`` — a key of a table, an item of a list of tables, a whole
        list of numbers or names — so a check skips what it cannot see). ``context``
        holds what the loader passed (e.g. the folder of the file). Errors and warnings both."""
        return []


def known(obj: _T | None, *names: str) -> TypeGuard[_T]:
    """Whether ``obj`` (a part handed to :meth:`Definition.checks`) and its fields ``names``
    all validated (are not ``None``).

    Examples
    --------
    >>> class S(Definition):
    ...     ts: float = 0.1
    >>> known(S.model_construct(ts=None), "ts"), known(S(), "ts"), known(None)
    (False, True, False)
    """
    return obj is not None and all(getattr(obj, n, None) is not None for n in names)


def _dotted(loc: tuple[Any, ...]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + shorten(str(part), 2 * MAX_NAME)
    return out


def text_problems(data: Any, source: str, loc: tuple[Any, ...] = ()) -> list[Problem]:
    """Control characters and over-long strings anywhere in ``data`` (keys included).

    Examples
    --------
    >>> [str(p) for p in text_problems({"name": "pa\\x00per", "a": ["x" * 20000]}, "s.toml")]
    ['s.toml: name: contains the control character U+0000 at position 2 (names and texts may not)', 's.toml: a[0]: is 20000 characters long; a string holds at most 10000']
    """
    out: list[Problem] = []
    stack: list[tuple[tuple[Any, ...], Any]] = [(loc, data)]
    while stack:
        here, node = stack.pop()
        if isinstance(node, dict):
            for key in node:
                bad = _CONTROL.search(key)
                if bad:
                    out.append(Problem(source, _dotted(here + (key,)), f"key contains the control character U+{ord(bad.group()):04X}"))
                elif len(key) > MAX_NAME:
                    out.append(Problem(source, _dotted(here + (key,)), f"key is {len(key)} characters long; a key holds at most {MAX_NAME}"))
            stack.extend((here + (key,), value) for key, value in reversed(node.items()))   # reported in file order
        elif isinstance(node, list):
            stack.extend((here + (i,), v) for i, v in reversed(list(enumerate(node))))
        elif isinstance(node, str):
            bad = _CONTROL.search(node)
            if bad:
                out.append(Problem(source, _dotted(here), f"contains the control character U+{ord(bad.group()):04X} at "
                                                          f"position {bad.start()} (names and texts may not)"))
            if len(node) > MAX_TEXT:
                out.append(Problem(source, _dotted(here), f"is {len(node)} characters long; a string holds at most {MAX_TEXT}"))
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
    """Whether ``part`` is ``model``'s discriminator tag (a ``Literal`` field)."""
    for field in model.model_fields.values():
        if typing.get_origin(field.annotation) is typing.Literal and part in typing.get_args(field.annotation):
            return True
    return False


def _resolve(model: type[BaseModel], loc: tuple[Any, ...], extra: bool = False) -> tuple[tuple[Any, ...], list[str]]:
    """Walk ``loc`` through the model's types: drop pydantic's internal parts (union tags,
    validator names, ``[key]`` markers) and return the cleaned location with the field names
    valid at its end. A part is kept where it names a field, a key of a table, an item of a list
    or (``extra``: the location of an unknown key) the unknown key itself, so a user's key that
    looks like an internal part (``a[b``, ``function-x``) is still located."""
    current: list[Any] = [model]
    clean: list[Any] = []
    for index, part in enumerate(loc):
        models = [t for tp in current for t in _unwrap(tp) if isinstance(t, type) and issubclass(t, BaseModel)]
        tagged = [m for m in models if isinstance(part, str) and _tag_of(m, part) and part not in m.model_fields]
        if tagged and len(models) > 1:
            current = tagged
            continue
        nxt: list[Any] = []
        named = False
        for tp in current:
            for t in _unwrap(tp):
                origin = typing.get_origin(t)
                if isinstance(t, type) and issubclass(t, BaseModel):
                    field = t.model_fields.get(str(part))
                    if field is not None:
                        nxt.append(field.annotation)
                    named = named or field is not None or (extra and index == len(loc) - 1)
                elif origin in (dict, typing.Mapping):
                    nxt.append(typing.get_args(t)[1])
                    named = True
                elif origin in (list, tuple) and typing.get_args(t):
                    nxt.append(typing.get_args(t)[0])
                    named = named or isinstance(part, int)
        if isinstance(part, str) and (part == "[key]" or not named):
            continue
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
    "literal_error": "must be one of {expected}", "string_too_long": "holds at most {max_length} characters",
    "string_pattern_mismatch": "may hold only the characters of the pattern {pattern}",
}


def _message(model: type[BaseModel], err: dict[str, Any]) -> tuple[str, str]:
    typ = err["type"]
    loc, names = _resolve(model, tuple(err["loc"]), typ == "extra_forbidden")
    ctx = err.get("ctx") or {}
    if typ == "extra_forbidden" and loc:
        key = str(loc[-1])
        _, siblings = _resolve(model, loc[:-1])
        return _dotted(loc), f"unknown key '{shorten(key)}'{did_you_mean(key, siblings)}"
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
    if typ == "string_too_long" and isinstance(err.get("input"), str):
        msg = f"{msg}, got {len(err['input'])}"
    elif typ not in ("value_error", "assertion_error", "too_short", "too_long") and "input" in err \
            and not isinstance(err["input"], (dict, list)):
        msg = f"{msg}, got {shorten(repr(err['input']))}"
    return _dotted(loc), msg


def located(model: type[BaseModel], exc: ValidationError, source: str) -> list[Problem]:
    """The errors of a failed validation as located problems."""
    out = []
    for err in exc.errors():
        where, msg = _message(model, dict(err))
        out.append(Problem(source, where, msg))
    return out


def _strip(data: Any, locs: list[tuple[Any, ...]]) -> Any:
    """A copy of ``data`` without the keys at ``locs`` (pydantic locations: parts that are not
    keys of the data, such as union tags, are skipped)."""
    out = copy.deepcopy(data)
    for loc in locs:
        node = out
        for i, part in enumerate(loc):
            last = i == len(loc) - 1
            if isinstance(node, dict) and part in node:
                if last:
                    del node[part]
                else:
                    node = node[part]
            elif isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node) and not last:
                node = node[part]
    return out


_FIELD_MODELS: dict[tuple[type[BaseModel], str], type[BaseModel]] = {}
_ADAPTERS: dict[Any, TypeAdapter[Any]] = {}
_INVALID = object()


def _field_value(model: type[BaseModel], name: str, data: dict[str, Any], context: dict[str, Any] | None) -> Any:
    """The validated value of field ``name`` of ``model`` alone, or ``_INVALID``."""
    key = (model, name)
    if key not in _FIELD_MODELS:
        field = model.model_fields[name]
        _FIELD_MODELS[key] = create_model(f"{model.__name__}_{name}", __config__=STRICT,  # type: ignore[call-overload]
                                          **{name: (field.annotation, field)})
    alias = model.model_fields[name].alias or name
    try:
        part = _FIELD_MODELS[key].model_validate({alias: data[alias]} if alias in data else {}, context=context)
    except ValidationError:
        return _INVALID
    return getattr(part, name)


def _item_value(tp: Any, value: Any, context: dict[str, Any] | None) -> Any:
    """``value`` validated as ``tp`` alone, or ``_INVALID``."""
    if tp not in _ADAPTERS:
        models = [t for t in _unwrap(tp) if isinstance(t, type) and issubclass(t, BaseModel)]
        _ADAPTERS[tp] = TypeAdapter(tp) if models else TypeAdapter(tp, config=STRICT)   # models carry their config
    try:
        return _ADAPTERS[tp].validate_python(value, context=context)
    except ValidationError:
        return _INVALID


def _model_in(tp: Any) -> type[BaseModel] | None:
    found = [t for t in _unwrap(tp) if t is not type(None)]
    return found[0] if len(found) == 1 and isinstance(found[0], type) and issubclass(found[0], BaseModel) else None


def _partial(model: type[BaseModel], data: dict[str, Any], errors: list[tuple[Any, ...]],
             context: dict[str, Any] | None) -> BaseModel:
    """``model`` built from ``data`` with every field that failed set to ``None`` (recursively:
    a table with a bad key keeps its good keys, a list of tables keeps its good items)."""
    fields: dict[str, Any] = {}
    for name, field in model.model_fields.items():
        key = field.alias or name
        mine = [loc[1:] for loc in errors if loc and loc[0] == key]
        if not mine:
            value = _field_value(model, name, data, context)
        elif key in data:
            value = _partial_value(field.annotation, data[key], mine, context)
        else:
            value = None
        fields[name] = None if value is _INVALID else value
    return model.model_construct(**fields)


def _partial_value(tp: Any, value: Any, errors: list[tuple[Any, ...]], context: dict[str, Any] | None) -> Any:
    """A table keeps its good keys and a list of tables its good items (a bad item is ``None``,
    or partial if it is of one table type); any other value that failed (a number, a list of
    numbers or names) is ``None`` as a whole."""
    sub = _model_in(tp)
    if sub is not None and isinstance(value, dict):
        return _partial(sub, value, errors, context)
    inner = [t for t in _unwrap(tp) if t is not type(None)]
    item_tp = (typing.get_args(inner[0]) or (Any,))[0] if len(inner) == 1 and typing.get_origin(inner[0]) is list else None
    if item_tp is not None and isinstance(value, list) and \
            any(isinstance(t, type) and issubclass(t, BaseModel) for t in _unwrap(item_tp)):
        out = []
        for i, item in enumerate(value):
            mine = [loc[1:] for loc in errors if loc and loc[0] == i]
            if not mine:
                v = _item_value(item_tp, item, context)
            else:
                v = _partial_value(item_tp, item, mine, context)
            out.append(None if v is _INVALID else v)
        return out
    return None


def validate_parts(model: type[M], data: Any, source: str, context: dict[str, Any] | None = None
                   ) -> tuple[M | None, dict[str, Any], list[Problem]]:
    """Validate ``data`` against ``model`` without letting one problem hide another.

    Returns the model (``None`` if anything is wrong), its top-level fields as far as they
    validated (by name; at any depth, a value that did not validate is ``None`` — a field of a
    table, an item of a list of tables) and every problem of steps 1–2 of the module docstring.
    :func:`validate` adds the model's :meth:`Definition.checks` and raises."""
    problems = text_problems(data, source)
    kind = getattr(model, "file_kind", "")
    if isinstance(data, dict) and kind and "kind" in data and "kind" not in model.model_fields:
        if data["kind"] != kind:
            problems.append(Problem(source, "kind", f"this is a '{shorten(str(data['kind']))}' file, but a {kind} "
                                                    f"file is needed here"))
        data = {k: v for k, v in data.items() if k != "kind"}
    try:
        obj = model.model_validate(data, context=context)
    except ValidationError as exc:
        errors = located(model, exc, source)
        failing = [e for e in exc.errors() if e["type"] != "extra_forbidden"]
        extra = [tuple(e["loc"]) for e in exc.errors() if e["type"] == "extra_forbidden"]
        if extra and isinstance(data, dict):        # unknown keys set aside: do the rest validate?
            data = _strip(data, extra)
            try:
                model.model_validate(data, context=context)
                failing = []
            except ValidationError as again:
                errors += located(model, again, source)
                failing = list(again.errors())
        parts: dict[str, Any] = {}
        if isinstance(data, dict):
            locs = [_resolve(model, tuple(e["loc"]), e["type"] == "extra_forbidden")[0] for e in failing]
            partial = _partial(model, data, locs, context)
            parts = {name: getattr(partial, name) for name in model.model_fields}
        taken = {p.location for p in problems}   # a set: a file may have tens of thousands of problems
        for p in errors:   # a string already refused in step 1 (or a location already reported) is not reported twice
            if p.location not in taken:
                problems.append(p)
                taken.add(p.location)
        return None, parts, problems
    return obj, {name: getattr(obj, name) for name in model.model_fields}, problems


def checked(model: type[BaseModel], parts: dict[str, Any], problems: list[Problem], source: str,
            context: dict[str, Any] | None = None) -> list[Problem]:
    """The problems of ``model``'s :meth:`Definition.checks` on ``parts``, except at locations
    that already have a problem (a value reported as wrong is not reported again)."""
    if not issubclass(model, Definition):
        return []
    seen = {p.location for p in problems}
    return [p for p in model.checks(parts, source, context or {}) if p.location not in seen]


def validate(model: type[M], data: Any, source: str, context: dict[str, Any] | None = None) -> M:
    """Validate ``data`` against ``model``; every problem becomes one located line, all at once.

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
    obj, parts, problems = validate_parts(model, data, source, context)
    problems += checked(model, parts, problems, source, context)
    errors = [p for p in problems if p.severity == "error"]
    if errors or obj is None:
        raise InputError(errors or problems)
    return obj
