"""Reading input files and turning every problem into an :class:`Issue` at a YAML path.

Shared by the scenario and sweep loaders: a YAML loader that refuses duplicate and
non-string keys and reports syntax errors with line and column, and the translation of
pydantic's errors into messages that name the path (``agents[1].speed: must be > 0``),
with a "did you mean" for misspelt keys.
"""

from __future__ import annotations

import difflib
import re
import sys
import types
import typing
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Any, NamedTuple

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

__all__ = [
    "MAX_FILE_BYTES",
    "InputError",
    "Issue",
    "StrictLoader",
    "StrictModel",
    "added",
    "allowed_keys",
    "digest_exclude",
    "error_locations",
    "exception_text",
    "format_path",
    "issues_from_pydantic",
    "read_yaml",
    "read_yaml_file",
    "short",
    "suggest",
]

#: Largest input file read (bytes). A choice: a 20,000-agent scenario is about 3 MB, and
#: reading stops here, so ``/dev/zero`` or a mistaken multi-GB file is one clear error.
MAX_FILE_BYTES = 64 * 2**20


class StrictModel(BaseModel):
    """Base of every input model: misspelt keys are errors, ``"30"`` is not a speed and
    ``true`` is not an id, NaN and infinity are never values, and a loaded model is
    immutable."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True)


#: The mark of a field added after scenarios were first digested (json_schema_extra).
_OMIT_DEFAULT = "omit_default"


def added(default: Any = None, *, default_factory: Any = None) -> Any:
    """A model field added to the scenario format later: while it holds its default it is
    left out of the scenario's digest (:func:`digest_exclude`), so every file written
    before it keeps its sha256 (``summary.json``, reruns into the same ``--out``)."""
    extra: dict[str, Any] = {"digest": _OMIT_DEFAULT}
    if default_factory is not None:
        return Field(default_factory=default_factory, json_schema_extra=extra)
    return Field(default, json_schema_extra=extra)


def digest_exclude(model: BaseModel) -> dict[Any, Any]:
    """The ``exclude`` argument of ``model_dump_json`` that leaves out every
    :func:`added` field holding its default, at any depth (models and lists of them)."""
    out: dict[Any, Any] = {}
    for name, info in type(model).model_fields.items():
        value = getattr(model, name)
        extra = info.json_schema_extra
        if (isinstance(extra, dict) and extra.get("digest") == _OMIT_DEFAULT
                and value == info.get_default(call_default_factory=True)):
            out[name] = True
        elif sub := _exclude_within(value):
            out[name] = sub
    return out


def _exclude_within(value: Any) -> dict[Any, Any]:
    if isinstance(value, BaseModel):
        return digest_exclude(value)
    if isinstance(value, list | tuple):
        return {k: sub for k, v in enumerate(value) if (sub := _exclude_within(v))}
    return {}


class Issue(NamedTuple):
    """One problem found in a scenario file."""

    path: str
    """Where it is, as a YAML path (``agents[1].speed``); empty for the whole file."""
    message: str
    """What is wrong, in words a scenario author can act on."""


class InputError(ValueError):
    """An input file (scenario or sweep) that cannot be used, with every problem found."""

    def __init__(self, issues: Sequence[Issue], source: str = "<input>") -> None:
        self.issues = list(issues)
        self.source = source
        lines = [f"{source}: {len(self.issues)} problem(s)"]
        lines += [f"  {i.path or '<file>'}: {i.message}" for i in self.issues]
        super().__init__("\n".join(lines))


# --------------------------------------------------------------------------- loading


class _Strict:
    """The rules of :class:`StrictLoader`, on either of PyYAML's parsers."""

    def construct_object(self, node: yaml.Node, deep: bool = False) -> Any:
        # PyYAML's constructors for explicit tags fail with bare IndexError, KeyError... on
        # values such as `!!float ""` or `!!bool x`: make those errors with a position.
        try:
            return super().construct_object(node, deep)  # type: ignore[misc]  # a mixin
        except (ValueError, LookupError, AttributeError, TypeError):
            tag = str(node.tag).replace("tag:yaml.org,2002:", "!!")
            value = short(node.value) if isinstance(node, yaml.ScalarNode) else node.id
            raise yaml.constructor.ConstructorError(
                None, None, f"cannot read {value} as {tag}", node.start_mark
            ) from None


class StrictLoader(_Strict, yaml.SafeLoader):
    """Safe YAML loader that refuses duplicate keys instead of keeping the last."""


#: The same rules on libyaml's C parser where PyYAML has it: about 4x faster (a 2 MB
#: file of 100,000 waypoints: 20 s in Python, measured in docs/scenario.md). Its error
#: messages differ, so a file it refuses is read again by :class:`StrictLoader`, whose
#: message (line, column, problem) is the one reported.
_FastLoader: Any = (type("FastStrictLoader", (_Strict, yaml.CSafeLoader), {})
                    if getattr(yaml, "__with_libyaml__", False) else None)


def _construct_mapping(loader: Any, node: yaml.MappingNode) -> dict[Any, Any]:
    loader.flatten_mapping(node)
    mapping: dict[Any, Any] = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        if not isinstance(key, str):
            # every key of a scenario is a name; `1:`, `null:` or `on:` is a slip (quote it)
            shown = f" {short(key)}" if isinstance(key, int | float | bool | None) else ""
            raise yaml.constructor.ConstructorError(
                None, None, f"mapping keys must be strings, got {type(key).__name__}{shown}",
                key_node.start_mark,
            )
        if key in mapping:
            mark = key_node.start_mark
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r}", mark
            )
        mapping[key] = loader.construct_object(value_node, deep=True)
    return mapping


for _loader in (StrictLoader, _FastLoader):
    if _loader is None:
        continue
    _loader.add_constructor(
        yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping  # type: ignore[arg-type]
    )
    # YAML 1.1 (PyYAML) reads `1e-3` and `1.0e3` as strings: it wants a dot and a signed
    # exponent. Scenario authors write `dt: 1e-3`, so read YAML 1.2 floats as numbers too.
    _loader.add_implicit_resolver(
        "tag:yaml.org,2002:float",
        re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
        list("-+0123456789."),
    )


#: Python frames a document's parse may use beyond the caller's (the readers construct
#: nested nodes recursively, a few frames a level). A choice: about 800 levels, far
#: beyond any scenario's ~10, and the same whatever the interpreter's recursion limit
#: (hypothesis, for one, raises it while its tests run: a 10,000-level document then
#: parsed, deterministically refused only with this bound).
PARSE_FRAMES = 2_500

#: Levels of nesting a document may have, checked on what was read: one rule whatever
#: the reader. Without it the limit was the reader's (libyaml's parser refuses 1,000
#: levels in PyYAML 6.0.5's wheels and none in 6.0.3's, which then read a 10,000-level
#: list; the pure-Python reader runs out of :data:`PARSE_FRAMES` at about 830 levels of
#: mappings, 1,250 of lists). A choice below all of them: a scenario has about 10.
MAX_DEPTH = 800


@contextmanager
def _bounded_stack(frames: int = PARSE_FRAMES) -> Iterator[None]:
    """The recursion limit set to the current depth plus ``frames`` while parsing."""
    depth, frame = 0, sys._getframe()
    while frame is not None:
        depth, frame = depth + 1, frame.f_back  # type: ignore[assignment]
    old = sys.getrecursionlimit()
    sys.setrecursionlimit(depth + frames)
    try:
        yield
    finally:
        sys.setrecursionlimit(old)


def read_yaml(text: str, source: str, error: type[InputError] = InputError) -> object:
    """Parse YAML ``text``; any problem raises ``error`` with line and column. A document
    nested deeper than :data:`MAX_DEPTH` levels (or than :data:`PARSE_FRAMES` allows its
    reader) is refused as nested too deeply."""
    with _bounded_stack():
        data = _read_yaml(text, source, error)
    if _depth(data) > MAX_DEPTH:
        raise error([Issue("", "invalid YAML: document nested too deeply")], source)
    return data


def _depth(data: object) -> int:
    """Levels of lists and mappings in ``data`` (a scalar: 0), without recursion. A node
    met again (a YAML alias: an alias bomb shares nodes billions of times) is measured
    once; a node inside itself (``&a [*a]``) counts its levels down to the repeat."""
    if not isinstance(data, list | dict):
        return 0
    height: dict[int, int] = {}
    inner: dict[int, list[Any]] = {}
    stack: list[tuple[Any, bool]] = [(data, False)]
    while stack:
        node, done = stack.pop()
        key = id(node)
        if done:
            height[key] = 1 + max(height[id(c)] for c in inner.pop(key))
            continue
        if key in height:
            continue
        kids = [c for c in (node.values() if type(node) is dict else node)
                if type(c) is list or type(c) is dict]
        if not kids:
            height[key] = 1
            continue
        height[key] = 0  # in progress: a repeat inside it ends the count there
        inner[key] = kids
        stack.append((node, True))
        stack.extend((c, False) for c in kids)
    return height[id(data)]


def _read_yaml(text: str, source: str, error: type[InputError]) -> object:
    if _FastLoader is not None:
        try:
            return yaml.load(text, Loader=_FastLoader)  # noqa: S506 - a CSafeLoader subclass
        except (yaml.YAMLError, RecursionError, ValueError):
            pass  # the pure-Python reader's message is the one reported (see _FastLoader)
    try:
        return yaml.load(text, Loader=StrictLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        what = exc.problem or exc.context or "invalid YAML"
        raise error([Issue("", f"invalid YAML: {where}{what}")], source) from None
    except RecursionError:
        raise error([Issue("", "invalid YAML: document nested too deeply")], source) from None
    except (yaml.YAMLError, ValueError) as exc:
        raise error([Issue("", f"invalid YAML: {exc}")], source) from None


def read_yaml_file(path: Path, error: type[InputError] = InputError) -> object:
    """Read and parse the YAML file ``path``; problems raise ``error``.

    At most :data:`MAX_FILE_BYTES` are read: a larger file (or an endless one such as
    ``/dev/zero``) is refused before anything is decoded.
    """
    try:
        with path.open("rb") as fh:
            raw = fh.read(MAX_FILE_BYTES + 1)
        if len(raw) > MAX_FILE_BYTES:
            limit = (f"{MAX_FILE_BYTES // 2**20} MiB" if MAX_FILE_BYTES % 2**20 == 0
                     else f"{MAX_FILE_BYTES} bytes")
            raise error([Issue("", f"file is larger than the limit of {limit}")], str(path))
        text = raw.decode("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise error([Issue("", f"cannot read file: {exc}")], str(path)) from None
    return read_yaml(text, str(path), error)


# ------------------------------------------------------------------ error messages


def format_path(loc: Sequence[int | str]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out


def _unwrap_models(annotation: Any) -> list[type[BaseModel]]:
    """Pydantic model classes reachable through Optional / list / Annotated."""
    origin = typing.get_origin(annotation)
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    if origin is Annotated:
        return _unwrap_models(typing.get_args(annotation)[0])
    if origin in (list, typing.Union, types.UnionType):
        found: list[type[BaseModel]] = []
        for arg in typing.get_args(annotation):
            found += _unwrap_models(arg)
        return found
    return []


def allowed_keys(root: type[BaseModel], loc: Sequence[int | str]) -> list[str]:
    """Field names of the model found by walking ``loc`` from the model ``root``."""
    models: list[type[BaseModel]] = [root]
    for part in loc:
        if isinstance(part, int):
            continue
        named = [m for m in models if m.__name__ == part]
        if named:  # a union branch's tag, named after its model: that branch only
            models = named
            continue
        if _is_branch_tag(part) and not any(part in m.model_fields for m in models):
            continue
        nxt: list[type[BaseModel]] = []
        for model in models:
            field = model.model_fields.get(part)
            if field is not None:
                nxt += _unwrap_models(field.annotation)
        models = nxt
    return sorted({name for model in models for name in model.model_fields})


def suggest(word: str, choices: Sequence[str]) -> str:
    close = difflib.get_close_matches(word, choices, n=1, cutoff=0.6)
    return f"; did you mean '{close[0]}'?" if close else ""


_MESSAGES = {
    "greater_than": "must be > {gt}",
    "greater_than_equal": "must be >= {ge}",
    "less_than": "must be < {lt}",
    "less_than_equal": "must be <= {le}",
    "finite_number": "must be a finite number (not NaN or infinity)",
    "missing": "is required",
    "float_type": "must be a number",
    "int_type": "must be an integer",
    "string_type": "must be a string",
    "list_type": "must be a list",
    "bool_type": "must be true or false",
    "too_short": "must have at least {min_length} item(s)",
    "too_long": "must have at most {max_length} item(s)",
    "model_type": "must be a mapping of keys",
    "dict_type": "must be a mapping of keys",
}


def exception_text(exc: BaseException) -> str:
    """``Type: message`` of ``exc`` for a report, even when its ``__str__`` raises (a
    user's law or module may raise anything)."""
    try:
        text = str(exc)
    except Exception:  # noqa: BLE001 - the message itself failed: say so, keep the type
        text = "<its message cannot be printed>"
    return f"{type(exc).__name__}: {text}"


def short(value: object, limit: int = 60) -> str:
    """``repr`` of a scalar, cut to ``limit`` characters; containers by type only.

    An alias bomb can make a value with billions of elements: never repr a container.
    """
    if not isinstance(value, str | int | float | bool | None):
        return type(value).__name__
    text = repr(value) if not isinstance(value, int) or abs(value) < 10**limit else "<huge int>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def issues_from_pydantic(
    exc: ValidationError, data: object, root: type[BaseModel]
) -> list[Issue]:
    """Issues at YAML paths. ``data`` is the validated input, to tell keys from pydantic's
    union tags; ``root`` is the model it was validated as, for "did you mean"."""
    issues: list[Issue] = []
    seen: set[tuple[str, str]] = set()
    for err in exc.errors():
        loc = _yaml_loc(data, err["loc"])
        kind = err["type"]
        if kind == "extra_forbidden":
            key = str(loc[-1])
            allowed = allowed_keys(root, err["loc"][:-1])  # with its union tags: the branch
            msg = f"unknown key{suggest(key, allowed)}"
            if allowed:
                msg += f" (allowed: {', '.join(allowed)})"
        elif kind == "literal_error":
            expected = (err.get("ctx") or {}).get("expected", "")
            given = err.get("input")
            msg = f"must be one of {expected}, got {short(given)}"
            if isinstance(given, str):
                msg += suggest(given, _literal_choices(expected))
        elif kind in _MESSAGES:
            msg = _MESSAGES[kind].format(**(err.get("ctx") or {}))
            if kind == "float_type" and type(err.get("input")) is int:
                msg += " of magnitude below 1.8e308"  # an int too large for a float
            elif kind.endswith("_type") and kind != "model_type":
                msg += f", got {type(err.get('input')).__name__}"
        else:
            msg = err["msg"]
        path = format_path(loc)
        if (path, msg) not in seen:  # union branches repeat the same complaint
            seen.add((path, msg))
            issues.append(Issue(path, msg))
    return issues


def error_locations(exc: ValidationError, data: object) -> list[tuple[int | str, ...]]:
    """The YAML location (keys and indices) of each of pydantic's errors, in order: what
    did not validate, so that checks of meaning can skip it and run on the rest."""
    return [tuple(_yaml_loc(data, err["loc"])) for err in exc.errors()]


def _literal_choices(expected: str) -> list[str]:
    """The values of pydantic's "expected" text for a Literal: ``'a', 'b' or 'c'``."""
    return re.findall(r"'((?:[^'\\]|\\.)*)'", expected)


def _yaml_loc(data: object, loc: Sequence[int | str]) -> list[int | str]:
    """The parts of a pydantic location that are YAML keys or indices.

    pydantic tags union branches ("Agent", "float", "none"...) in the location. A part
    is such a tag only if it looks like one and is not a key of the document there, so
    a user's key named ``str`` is still reported where it is.
    """
    kept: list[int | str] = []
    node = data
    for part in loc:
        if isinstance(node, Mapping) and part in node:
            node = node[part]
        elif isinstance(node, list) and isinstance(part, int) and -len(node) <= part < len(node):
            node = node[part]
        elif isinstance(part, str) and _is_branch_tag(part):
            continue
        else:
            node = None  # a missing key: nothing below it
        kept.append(part)
    return kept


def _is_branch_tag(part: str) -> bool:
    # a tagged union's branches are tagged with their model's class name (CamelCase, or
    # _Private); the scenario's own keys are snake_case
    if part[:1].isupper() or part.startswith("_"):
        return True
    return part in {"Agent", "float", "int", "none", "str", "list[float]", "constrained-int",
                    "constrained-float", "function-after[...]"} or part.startswith(
        ("function-", "constrained-", "list[", "dict[", "nullable[")
    )
