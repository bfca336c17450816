"""Reading and writing fuzzy systems: ``load``/``loads``/``dump``/``dumps`` for TOML and MATLAB
``.fis``, the check behind ``workbench check``, and ``migrate`` (comments kept).

- Reading returns a :class:`~workbench.fuzzy.system.FuzzySystem`, every problem of the file at
  once, each located. A file in the first form (binding keys inside the variables, see
  :mod:`~workbench.fuzzy.legacy`) still loads, with a one-line :class:`LegacyFormWarning`.
- Writing TOML lays the file out as the shipped ones are (inline term tables, one ``[[rules]]``
  block per rule); :func:`rewrite` updates an existing file to new content changing only what
  differs, so its comments and layout stay (tomlkit) — ``migrate`` uses it, and so can any tool
  that edits a rule file.
- Writing ``.fis`` first asks :func:`workbench.fuzzy.fis.fis_problems` what the format cannot
  hold and refuses, located, before anything is written.

``loads(dumps(rb)) == rb`` for every rule base; ``.fis`` round trips keep what ``.fis`` holds.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import workbench.files as files
from workbench.errors import InputError, Problem
from workbench.fuzzy.definition import RuleBase, from_any_form, to_data
from workbench.fuzzy.legacy import LegacyFormWarning, convert, is_legacy, note
from workbench.fuzzy.system import FuzzySystem

FORMATS = (".toml", ".fis")


def read_bytes(path: Path) -> bytes:
    """A user's rule file, through the workbench's one reader of user files (regular files only,
    size limit)."""
    return files.read_user_file(path, "rulebase")


def _decode(raw: bytes, source: str) -> str:
    if b"\x00" in raw:
        raise InputError(Problem(source, "", "is a binary file, not a text rule base"))
    try:
        return raw.decode("utf-8").removeprefix("\ufeff")
    except UnicodeDecodeError as exc:
        raise InputError(Problem(source, "", f"is not UTF-8 text (byte {exc.start})")) from None


def _format(path: Path, source: str) -> str:
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise InputError(Problem(source, "", f"'{path}': expected a rule base (.toml or .fis)"))
    return suffix


def from_data(data: Any, source: str = "rulebase") -> FuzzySystem:
    """A fuzzy system from plain data in either form (a note is issued for the old one)."""
    rb, old = from_any_form(data, source, FuzzySystem)
    if old:
        warnings.warn(note(source), LegacyFormWarning, stacklevel=3)
    return rb  # type: ignore[return-value]


def loads(text: str, source: str = "rulebase", format: str = ".toml") -> FuzzySystem:
    """A fuzzy system from TOML (either form) or ``.fis`` text (``format=".fis"``)."""
    if format.lower().lstrip(".") == "fis":
        from workbench.fuzzy.fis import loads_fis

        return loads_fis(text, source)
    return from_data(files.parse_toml(text, source), source)


def load(path: str | Path) -> FuzzySystem:
    """A fuzzy system from a ``.toml`` or ``.fis`` file (every problem located in the file)."""
    path = Path(path)
    fmt = _format(path, str(path))
    return loads(_decode(read_bytes(path), str(path)), str(path), fmt)


def _inline(value: dict[str, Any]) -> Any:
    import tomlkit

    table = tomlkit.inline_table()
    table.update(value)
    return table


def _binding_table(binding: dict[str, Any]) -> Any:
    """The ``[binding]`` table laid out for reading: scalars, ``inputs`` inline, one inline table per output."""
    import tomlkit

    table = tomlkit.table()
    for key, value in binding.items():
        if isinstance(value, dict) and value and all(isinstance(v, dict) for v in value.values()):
            sub = tomlkit.table()
            for k, v in value.items():
                sub.add(k, _inline(v))
            table.add(key, sub)
        else:
            table.add(key, _inline(value) if isinstance(value, dict) else value)
    return table


def dumps(rb: RuleBase, format: str = ".toml") -> str:
    """The rule base as TOML text laid out like the shipped files, or as ``.fis`` text."""
    if format.lower().lstrip(".") == "fis":
        from workbench.fuzzy.fis import dumps_fis

        return dumps_fis(rb)
    import tomlkit

    data = to_data(rb)
    doc = tomlkit.document()
    for key in ("name", "type", "description", "author", "notes"):
        if data.get(key) not in (None, "") or key in ("name", "type"):
            doc.add(key, data[key])
    inference = tomlkit.table()
    inference.update(data["inference"])
    doc.add("inference", inference)
    for group in ("inputs", "outputs"):
        sup = tomlkit.table(is_super_table=True)
        for name, var in data[group].items():
            table = tomlkit.table()
            for key in ("unit", "description", "universe", "resolution"):
                if var.get(key) not in (None, ""):
                    table.add(key, var[key])
            for tname, term in var["terms"].items():
                table.add(tomlkit.key(["terms", tname]), _inline(term))
            sup.add(name, table)
        doc.add(group, sup)
    rules = tomlkit.aot()
    for rule in data["rules"]:
        table = tomlkit.table()
        for key, value in rule.items():
            if (key, value) not in (("join", "and"), ("weight", 1.0)):   # the defaults, left out
                table.add(key, _inline(value) if isinstance(value, dict) else value)
        rules.append(table)
    doc.add("rules", rules)
    if "binding" in data:
        doc.add("binding", _binding_table(data["binding"]))
    return tomlkit.dumps(doc)


def refuse_unwritable(rb: RuleBase, path: Path, source: str = "argument OUT") -> None:
    """Raise the located problems of writing ``rb`` to ``path``'s format (before anything is written)."""
    if _format(path, source) == ".fis":
        from workbench.fuzzy.fis import fis_problems

        problems = fis_problems(rb, source)
        if problems:
            raise InputError(problems)


def dump(rb: RuleBase, path: str | Path) -> None:
    """Write ``rb`` to ``path`` (``.toml`` or ``.fis`` by extension), atomically; what the format
    cannot hold is refused first, nothing written."""
    path = Path(path)
    refuse_unwritable(rb, path, str(path))
    files.write_text_atomic(path, dumps(rb, path.suffix))


def _plain(item: Any) -> Any:
    return item.unwrap() if hasattr(item, "unwrap") else item


def _merge_table(old: Any, full: dict[str, Any], minimal: dict[str, Any]) -> None:
    """Change the tomlkit table ``old`` in place to hold ``full``, touching only what differs: a
    key the file leaves out stays out while its value is the default (``minimal`` holds only the
    values that are not defaults), a key the file has stays while the content still has it."""
    from tomlkit.items import AoT, InlineTable

    for key in [k for k in old.keys() if k not in full]:
        del old[key]
    for key, value in full.items():
        if key not in old:
            if key in minimal:
                # a new table goes in as its siblings are: inline among inline tables (a new term beside
                # the others, laid out `terms.NAME = {...}`), else as a table of its own
                inline = isinstance(old, InlineTable) or any(isinstance(v, InlineTable) for v in old.values())
                old[key] = (_binding_table(minimal[key]) if key == "binding" and not isinstance(old, InlineTable) else
                            _inline(minimal[key]) if isinstance(value, dict) and inline else minimal[key])
            continue
        item, sub = old[key], minimal.get(key)
        if isinstance(value, dict) and hasattr(item, "keys"):
            _merge_table(item, value, sub if isinstance(sub, dict) else {})
        elif isinstance(item, AoT) and isinstance(value, list) and len(item) == len(value) and all(
                isinstance(v, dict) for v in value):
            subs = sub if isinstance(sub, list) and len(sub) == len(value) else [{}] * len(value)
            for table, v, m in zip(item, value, subs):
                _merge_table(table, v, m)
        elif _plain(item) != value:
            old[key] = _inline(value) if isinstance(value, dict) and isinstance(item, InlineTable) else value


def rewrite(text: str, rb: RuleBase, source: str = "rulebase") -> str:
    """The TOML ``text`` changed to hold rule base ``rb``, changing only what differs: comments,
    order and layout of everything else stay as the user wrote them, and defaults the file
    leaves out stay out."""
    import tomlkit
    from tomlkit.exceptions import ParseError

    try:
        doc = tomlkit.parse(text)
    except ParseError as exc:
        raise InputError(Problem(source, f"line {exc.line}, column {exc.col}", f"TOML syntax error: {exc}")) from None
    _merge_table(doc, to_data(rb), rb.model_dump(by_alias=True, exclude_none=True, exclude_defaults=True))
    return tomlkit.dumps(doc)


def migrate_text(text: str, source: str = "rulebase") -> tuple[str, bool]:
    """Old-form TOML text in today's form, comments kept, and whether anything changed. Only
    valid files are migrated (the result is validated too)."""
    data = files.parse_toml(text, source)
    if not is_legacy(data):
        from_data(data, source)
        return text, False
    new, problems = convert(data, source)
    try:
        rb = from_any_form(new, source)[0]
    except InputError as exc:
        problems += exc.problems
    if problems:
        raise InputError(problems)
    # the [binding] table rewrite() added is the file's last table; a "[binding]" line earlier on can
    # only be inside a multi-line string (notes), which must keep its text
    head, header, tail = rewrite(text, rb, source).rpartition("\n[binding]\n")
    return (head + "\n# How the robot's tracking controller reads and drives this system (workbench migrate moved\n"
            "# it here from the variables; see docs/rulebases.md)." + header + tail), True


def migrate(path: str | Path, out: str | Path | None = None) -> bool:
    """Rewrite an old-form rule file in today's form (to ``out``, default in place), keeping its
    comments; False when it was already in today's form (nothing written)."""
    path = Path(path)
    if _format(path, str(path)) != ".toml":
        raise InputError(Problem(str(path), "", "only TOML rule files have an old form to migrate"))
    text, changed = migrate_text(_decode(read_bytes(path), str(path)), str(path))
    if changed or out is not None:
        files.write_text_atomic(Path(out) if out is not None else path, text)
    return changed


def check_file(path: Path) -> list[Problem]:
    """``workbench check`` for a fuzzy system alone (``.toml`` or ``.fis``): raise its errors,
    return its warnings (summarised, see :func:`workbench.fuzzy.checks.warnings_of`)."""
    from workbench.fuzzy.checks import warnings_of

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", LegacyFormWarning)
        rb = load(path)
    notes = [Problem(str(path), "", str(w.message).removeprefix(f"{path}: "), "warning") for w in caught
             if issubclass(w.category, LegacyFormWarning)]
    return notes + warnings_of(rb, str(path))
