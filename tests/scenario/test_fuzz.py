"""Any text given as a scenario either loads or is refused with errors at YAML paths.

The property, for arbitrary YAML documents and for mutations of valid scenarios:
``parse_scenario(text)`` returns a :class:`Scenario` or raises :class:`ScenarioError`
whose every issue is either about the whole file (path "", with a message) or names a
path that exists in the document, or a key missing from a mapping that does exist there.
Never another exception, never a hang (a deadline per case), never an error message
out of proportion to the input (alias bombs).

Runs are derandomised (no example database), so CI sees the same cases every time. The
default run generates about 600 cases; ``-m slow`` runs the same properties on 20 times
as many. (There is no sweep loader yet, so only the scenario loader is fuzzed.)
"""

from __future__ import annotations

import copy
import math
import os
import re
import subprocess
import sys
import textwrap
import time
from collections.abc import Mapping
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import BaseModel

from circnav_phys import validation
from circnav_phys.scenario import model as scenario_module
from circnav_phys.scenario.model import (
    MAX_AGENTS,
    MAX_STEPS,
    Scenario,
    ScenarioError,
    parse_scenario,
)
from circnav_phys.validation import MAX_DEPTH, read_yaml
from tests.conftest import HEAD_ON
from tests.paths import ROOT

DEFAULT = yaml.safe_load(
    (ROOT / "circnav_phys" / "data" / "default.yaml").read_text()
)

#: Every key any scenario mapping may hold: an issue may name one that is missing.
FIELD_NAMES = {
    name
    for obj in vars(scenario_module).values()
    if isinstance(obj, type) and issubclass(obj, BaseModel)
    for name in obj.model_fields
}

#: Per-case deadline: a hang guard, not a speed target (these machines are shared: a
#: 10,000-level document once took 7 s under load). Far below any real hang.
DEADLINE_MS = 60_000
FAST = 1
SLOW = 20


def _settings(n: int) -> settings:
    return settings(max_examples=n, derandomize=True, database=None, deadline=DEADLINE_MS,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


# ------------------------------------------------------------------ the property


def _resolves(node: object, rest: str, first: bool = True) -> bool:
    """Whether YAML path ``rest`` names a node below ``node``, or a key missing there.

    Keys may hold "." or "[", so every key that fits is tried.
    """
    if rest == "":
        return True
    if isinstance(node, list):
        m = re.match(r"\[(-?\d+)\]", rest)
        return (m is not None and -len(node) <= int(m[1]) < len(node)
                and _resolves(node[int(m[1])], rest[m.end():], first=False))
    if not first:
        if not rest.startswith("."):
            return False
        rest = rest[1:]
    if not isinstance(node, Mapping):
        return False
    for key in node:
        if (isinstance(key, str) and rest.startswith(key)
                and rest[len(key):len(key) + 1] in ("", ".", "[")
                and _resolves(node[key], rest[len(key):], first=False)):
            return True
    return rest in FIELD_NAMES and rest not in node  # a required or implied key, missing


def _document(text: str) -> object:
    """The document as the loader reads it: its own reader (libyaml's parser where PyYAML
    has it, which accepts a few spellings the pure-Python one refuses, such as a tab after
    a key's colon), with the same duplicate-key and string-key rules."""
    return read_yaml(text, "<fuzz>")


def check_property(text: str) -> Scenario | ScenarioError:
    """Parse ``text``; fail the test unless the outcome satisfies the property."""
    start = time.perf_counter()
    outcome: Scenario | ScenarioError
    try:
        outcome = parse_scenario(text)
    except ScenarioError as exc:
        outcome = exc
    elapsed = time.perf_counter() - start
    assert elapsed < DEADLINE_MS / 1000, f"took {elapsed:.1f} s"
    if isinstance(outcome, Scenario):
        s = outcome
        assert 1 <= s.n_steps <= MAX_STEPS
        assert 1 <= len(s.all_agents) <= MAX_AGENTS
        assert all(math.isfinite(v) for a in s.all_agents for v in (*a.position, a.speed))
        s.digest()
        return s
    exc = outcome
    assert exc.issues, "a ScenarioError must name at least one problem"
    assert len(str(exc)) <= 20_000 + 10 * len(text), "error out of proportion to the input"
    whole_file = [i for i in exc.issues if i.path == ""]
    for issue in exc.issues:
        assert isinstance(issue.message, str) and issue.message.strip(), issue
    if len(whole_file) == len(exc.issues):
        return exc
    doc = _document(text)  # it parsed, or every issue would be whole-file
    for issue in exc.issues:
        if issue.path:
            assert _resolves(doc, issue.path), f"{issue} names no path of the document"
    return exc


# ------------------------------------------------------------------ strategies

_SCALARS = st.one_of(
    st.none(), st.booleans(), st.integers(), st.integers(-(10**400), 10**400),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=20),
    st.sampled_from([0, -1, 1e308, -1e308, 5e-324, 10**400, -(10**400), "", "30", "paper",
                     "constant_turn", "leader", "follower", "ccw", "nearest", "raycast",
                     "ünïcødé", "😀", "\u202e", "\x85", "null", "~", "yes"]),
)
_VALUES = st.recursive(
    _SCALARS,
    lambda inner: st.one_of(st.lists(inner, max_size=4),
                            st.dictionaries(st.text(max_size=8), inner, max_size=4)),
    max_leaves=12,
)

_TOKENS = st.sampled_from([
    "{", "}", "[", "]", ":", ": ", "-", "- ", ",", "\n", "  ", "? ", "'", '"', "#", "|", ">",
    "&a ", "*a", "&b ", "*b", "<<: ", "!!binary ", "!!str ", "!!float ", "!!python/name:x ",
    "!<tag:x> ", "%YAML 1.1\n", "---\n", "...\n", ".nan", ".inf", "-.inf", "1e400", "1e308",
    "10" * 200, "0x1F", "0o17", "1_000", "2001-12-14", "name", "agents", "duration", "dt",
    "id", "speed", "position", "events", "add", "remove", "time", "law", "role", "null",
    "true", "ü", "😀", "\t", "\x00", "\ufeff", "\r",
])


@st.composite
def _token_soup(draw: st.DrawFn) -> str:
    return "".join(draw(st.lists(_TOKENS, max_size=40)))


@st.composite
def _dumped(draw: st.DrawFn) -> str:
    """An arbitrary mapping or other value, written as YAML (block or flow)."""
    data = draw(st.one_of(st.dictionaries(st.text(max_size=10), _VALUES, max_size=6), _VALUES))
    return yaml.safe_dump(data, allow_unicode=draw(st.booleans()),
                          default_flow_style=draw(st.sampled_from([None, False, True])))


def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    """Every key path of a document, so a mutation can pick one."""
    out = [prefix]
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for k, v in enumerate(node):
            out += _paths(v, (*prefix, k))
    return out


#: Stand-ins in the data, replaced in the YAML text by what data cannot hold.
_DEEP, _BOMB = "__deep_nesting__", "__alias_bomb__"
_BOMB_DEFS = "_lol: [&l0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]" + "".join(
    f", &l{i} [{', '.join([f'*l{i - 1}'] * 9)}]" for i in range(1, 9)) + "]\n"


def _misspell(draw: st.DrawFn, key: str) -> str:
    if key and draw(st.booleans()):
        k = draw(st.integers(0, len(key) - 1))
        return key[:k] + key[k + 1:]
    return draw(st.one_of(st.just(key + "s"), st.just(key.upper()), st.text(min_size=1,
                                                                           max_size=6)))


@st.composite
def _mutated(draw: st.DrawFn, base: dict) -> str:
    """``base`` with a few keys deleted, renamed or given hostile values, then written."""
    data = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(_paths(data)))
        if not path:
            continue
        parent = data
        for part in path[:-1]:
            parent = parent[part]
        last = path[-1]
        action = draw(st.sampled_from(["delete", "value", "value", "value", "rename", "deep",
                                       "bomb", "extra"]))
        if action == "delete":
            del parent[last]
        elif action == "rename" and isinstance(last, str):
            parent[_misspell(draw, last)] = parent.pop(last)
        elif action == "deep":
            parent[last] = _DEEP
        elif action == "bomb":
            parent[last] = _BOMB
        elif action == "extra" and isinstance(parent, dict):
            parent[draw(st.text(min_size=1, max_size=8))] = draw(_VALUES)
        elif action == "extra":
            parent.append(copy.deepcopy(parent[last]))  # e.g. a duplicate agent
        else:
            parent[last] = draw(_VALUES)
    text = yaml.safe_dump(data, allow_unicode=True, default_flow_style=draw(
        st.sampled_from([None, False])), sort_keys=False)
    depth = draw(st.sampled_from([50, 300, 1_000, 10_000]))
    text = text.replace(repr(_DEEP), "[" * depth + "]" * depth).replace(_DEEP, "[]")
    if _BOMB in text:
        text = _BOMB_DEFS + text.replace(repr(_BOMB), "*l8").replace(_BOMB, "*l8")
    if draw(st.booleans()):  # duplicate one line: often a duplicate key
        lines = text.splitlines(keepends=True)
        k = draw(st.integers(0, len(lines) - 1))
        lines.insert(k, lines[k])
        text = "".join(lines)
    return text


def _binary(raw: bytes) -> str:
    """Bytes as the text a reader might make of them: lone surrogates and all."""
    return raw.decode("utf-8", errors="surrogateescape")


# ------------------------------------------------------------------ the tests


def _fuzz(strategy: st.SearchStrategy[str], n: int, name: str) -> tuple[Any, Any]:
    """The property over ``strategy``: ``n`` cases by default, ``SLOW * n`` under -m slow."""

    def prop() -> Any:
        def run(text: str) -> None:
            check_property(text)
        return run

    fast = _settings(FAST * n)(given(strategy)(prop()))
    slow = pytest.mark.slow(_settings(SLOW * n)(given(strategy)(prop())))
    fast.__name__, slow.__name__ = f"test_{name}", f"test_{name}_long"
    return fast, slow


test_arbitrary_text, test_arbitrary_text_long = _fuzz(st.text(max_size=200), 100,
                                                      "arbitrary_text")
test_binary_garbage, test_binary_garbage_long = _fuzz(st.binary(max_size=200).map(_binary), 50,
                                                      "binary_garbage")
test_yaml_token_soup, test_yaml_token_soup_long = _fuzz(_token_soup(), 100, "yaml_token_soup")
test_arbitrary_documents, test_arbitrary_documents_long = _fuzz(_dumped(), 100,
                                                                "arbitrary_documents")
test_mutated_head_on, test_mutated_head_on_long = _fuzz(_mutated(HEAD_ON), 150,
                                                        "mutated_head_on")
test_mutated_default, test_mutated_default_long = _fuzz(_mutated(DEFAULT), 100,
                                                        "mutated_default")

#: Cases generated by the tests above in the default run, and under -m slow.
DEFAULT_CASES = FAST * (100 + 50 + 100 + 100 + 150 + 100)
assert DEFAULT_CASES >= 500


# ------------------------------------------------------------ fixed hostile inputs


def _dump(data: dict) -> str:
    return yaml.safe_dump(data, sort_keys=False)


def test_the_mutation_bases_are_valid():
    assert isinstance(check_property(_dump(HEAD_ON)), Scenario)
    assert isinstance(check_property(_dump(DEFAULT)), Scenario)


@pytest.mark.parametrize("text", [
    "[" * 10_000 + "]" * 10_000,
    "{a: " * 10_000 + "1" + "}" * 10_000,
    "".join("  " * k + "-\n" for k in range(3_000)),
    _dump(HEAD_ON).replace("target:\n- 0.0\n- 0.0", "target: " + "[" * 10_000 + "]" * 10_000),
], ids=["flow-lists", "flow-mappings", "block-lists", "inside-a-scenario"])
def test_ten_thousand_nested_levels_are_one_error_not_a_recursion_traceback(text):
    exc = check_property(text)
    assert isinstance(exc, ScenarioError)
    assert exc.issues == [("", "invalid YAML: document nested too deeply")]


def test_nesting_is_refused_whatever_the_recursion_limit(monkeypatch):
    """hypothesis raises the interpreter's recursion limit while its tests run, and the
    10,000-level documents above then parsed (three failures in a full test run): the
    reader bounds its own stack (and MAX_DEPTH refuses what was read, so the bound is
    checked directly: the limit in force while the document is parsed). The control: a
    shallow document still reads."""
    limits: list[int] = []
    parse = validation._read_yaml

    def watched(*args: Any) -> object:
        limits.append(sys.getrecursionlimit())
        return parse(*args)

    monkeypatch.setattr(validation, "_read_yaml", watched)
    old = sys.getrecursionlimit()
    sys.setrecursionlimit(200_000)
    try:
        exc = check_property("[" * 10_000 + "]" * 10_000)
        assert limits and max(limits) < 200_000  # the reader's own bound, not the caller's
        assert sys.getrecursionlimit() == 200_000  # the caller's limit given back
        assert read_yaml("a: [1, [2, [3]]]", "x") == {"a": [1, [2, [3]]]}
    finally:
        sys.setrecursionlimit(old)
    assert isinstance(exc, ScenarioError)
    assert exc.issues == [("", "invalid YAML: document nested too deeply")]


_NESTINGS = {
    "flow-lists": lambda n: "[" * n + "]" * n,
    "flow-mappings": lambda n: "{a: " * n + "1" + "}" * n,
    "block-lists": lambda n: "".join("  " * k + "-\n" for k in range(n)),
    "block-mappings": lambda n: "".join("  " * k + "a:\n" for k in range(n)) + "  " * n + "1\n",
}


@pytest.mark.parametrize("reader", ["libyaml", "python"])
@pytest.mark.parametrize("kind", list(_NESTINGS))
def test_the_nesting_limit_is_the_same_for_every_reader_and_kind(kind, reader, monkeypatch):
    """One limit, MAX_DEPTH levels, not the reader's: PyYAML 6.0.3's libyaml read a
    10,000-level list (6.0.5's refuses 1,000 levels), the pure-Python reader runs out of
    frames at ~830 levels of mappings and ~1,250 of lists. 900 levels were read by
    libyaml (lists) and the Python reader (lists) before the limit was checked."""
    if reader == "python":
        monkeypatch.setattr(validation, "_FastLoader", None)
    elif validation._FastLoader is None:
        pytest.skip("this PyYAML has no libyaml")
    make = _NESTINGS[kind]
    assert validation._depth(read_yaml(make(MAX_DEPTH), "x")) == MAX_DEPTH
    for n in (MAX_DEPTH + 1, 900):
        with pytest.raises(validation.InputError, match="document nested too deeply"):
            read_yaml(make(n), "x")


def test_the_depth_counts_shared_and_self_containing_nodes_once():
    shared: list[Any] = [1]
    for _ in range(60):  # 2**60 paths, 61 levels
        shared = [shared, shared]
    itself: list[Any] = []
    itself.append(itself)
    assert [validation._depth(x) for x in (1, [], {"a": [1]}, shared, itself)] == [0, 1, 2, 61, 1]
    bomb = read_yaml("a: &a [1]\nb: &b [*a, *a, *a]\nc: [*b, *b, *b]", "x")
    assert validation._depth(bomb) == 4  # the mapping, c, b, a


@pytest.mark.parametrize("where", ["topology", "name", "agents", "target", "physics",
                                   "agents[0].gains", "agents[0].law"])
def test_an_alias_bomb_is_refused_without_expanding_it(where):
    data = copy.deepcopy(HEAD_ON)
    if where.startswith("agents[0]."):
        data["agents"][0][where.split(".")[1]] = _BOMB
    else:
        data[where] = _BOMB
    text = _BOMB_DEFS + _dump(data).replace(_BOMB, "*l8")
    exc = check_property(text)
    assert isinstance(exc, ScenarioError)


def test_an_alias_bomb_stays_within_time_and_memory(tmp_path):
    # In a child with 1.5 GB of address space: expanding 9^9 strings needs far more.
    data = copy.deepcopy(HEAD_ON)
    data["topology"] = _BOMB
    data["agents"][0]["law"] = _BOMB
    path = tmp_path / "bomb.yaml"
    path.write_text(_BOMB_DEFS + _dump(data).replace(_BOMB, "*l8"))
    child = textwrap.dedent(f"""
        import resource
        resource.setrlimit(resource.RLIMIT_AS, (1_500_000_000, 1_500_000_000))
        from circnav_phys.scenario.model import ScenarioError, load_scenario
        try:
            load_scenario({str(path)!r})
        except ScenarioError as exc:
            print(len(str(exc)))
    """)
    done = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True,
                          timeout=60, env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
    assert done.returncode == 0, done.stderr
    assert int(done.stdout) < 5_000


@pytest.mark.parametrize(("text", "path"), [
    ("str: 1\n", "str"),  # a key that looks like a pydantic union tag
    ("none: 1\n", "none"),
    ("Agent: 1\n", "Agent"),
    ("function-after[x]: 1\n", "function-after[x]"),
])
def test_a_key_named_like_a_pydantic_union_tag_is_reported_where_it_is(text, path):
    exc = check_property(_dump(HEAD_ON) + text)
    assert isinstance(exc, ScenarioError)
    assert [i.path for i in exc.issues] == [path]


@pytest.mark.parametrize(("replace", "path", "fragment"), [
    (("duration: 2.0", "duration: 1.0e+308"), "dt", "exceeds"),
    (("dt: 0.001", "dt: 5.0e-324"), "dt", "exceeds"),
    (("id: 1\n", f"id: {10**400}\n"), "agents[0].id", "must be <= 9223372036854775807"),
    (("speed: 30.0\n", f"speed: {10**400}\n"), "agents[0].speed", "magnitude below"),
])
def test_huge_and_tiny_numbers_are_errors_at_their_path(replace, path, fragment):
    text = _dump(HEAD_ON)
    assert replace[0] in text
    exc = check_property(text.replace(*replace, 1))
    assert isinstance(exc, ScenarioError)
    assert any(i.path == path and fragment in i.message for i in exc.issues), exc.issues


def test_floats_written_without_a_dot_are_numbers():
    # YAML 1.1 read `1e-3` as a string, so `dt: 1e-3` was "must be a number, got str".
    s = check_property(_dump(HEAD_ON).replace("dt: 0.001", "dt: 1e-3").replace(
        "duration: 2.0", "duration: 2E0"))
    assert isinstance(s, Scenario)
    assert (s.dt, s.duration) == (1e-3, 2.0)


def test_a_non_string_key_is_a_whole_file_error_with_line_and_column():
    exc = check_property(_dump(HEAD_ON) + "1: x\n")
    assert isinstance(exc, ScenarioError)
    assert exc.issues[0].path == ""
    assert "mapping keys must be strings, got int 1" in exc.issues[0].message
    assert re.search(r"line \d+, column \d+", exc.issues[0].message)


@pytest.mark.parametrize(("text", "message"), [
    ('dt: !!float ""\n', "line 1, column 5: cannot read '' as !!float"),
    ("seed: !!int\n", "line 1, column 7: cannot read '' as !!int"),
    ("topology: !!bool x\n", "line 1, column 11: cannot read 'x' as !!bool"),
    ("name: !!timestamp x\n", "line 1, column 7: cannot read 'x' as !!timestamp"),
])
def test_an_explicit_tag_on_a_bad_value_is_a_yaml_error_with_its_position(text, message):
    # PyYAML raised bare IndexError, KeyError or AttributeError for these (found by fuzzing).
    exc = check_property(text)
    assert isinstance(exc, ScenarioError)
    assert exc.issues == [("", f"invalid YAML: {message}")]
