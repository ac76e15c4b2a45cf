"""Scenario files: the public YAML contract, validated before anything runs.

A scenario is loaded in three stages, each of which reports every problem it finds
with the YAML path that holds it (``agents[1].speed: must be > 0``):

1. YAML syntax, with line and column, and duplicate mapping keys (PyYAML would
   silently keep the last one);
2. structure and types, by pydantic models with ``extra="forbid"`` so a misspelt key
   is an error with a "did you mean" suggestion;
3. meaning: duplicate ids, overlapping starting disks, unknown law names, events
   outside ``[0, duration]``, removal of an unknown or absent agent, an entering disk
   that overlaps another one at its entry time (computed from the exact motion when
   the other agents move with constant turn rates, else from their start positions
   and reported at run time as well).

Every key and default is documented in ``docs/scenario.md``.
"""

from __future__ import annotations

import difflib
import hashlib
import math
import re
import types
import typing
from collections.abc import Mapping, Sequence
from fractions import Fraction
from pathlib import Path
from typing import Annotated, Any, Literal, NamedTuple

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

__all__ = [
    "MAX_AGENTS",
    "Agent",
    "Event",
    "FollowerGains",
    "Issue",
    "LeaderGains",
    "Scenario",
    "ScenarioError",
    "load_scenario",
    "parse_scenario",
    "scenario_from_mapping",
]

#: Largest number of agents (initial plus entering) a scenario may declare. A choice:
#: far above the benchmarks' 5,000, low enough that a typo cannot ask for 10^9 columns.
MAX_AGENTS = 20_000

#: Largest number of simulation steps (duration / dt). Guards against ``dt: 1e-12``.
MAX_STEPS = 50_000_000

PositiveFloat = Annotated[float, Field(gt=0)]
NonNegFloat = Annotated[float, Field(ge=0)]
Vec2 = Annotated[list[float], Field(min_length=2, max_length=2)]
#: Agent ids are stored in int64 arrays (trajectory.npz ``ids``), so they must fit one.
AgentId = Annotated[int, Field(ge=0, le=2**63 - 1)]


class _Model(BaseModel):
    # strict: "30" is not a speed and true is not an id; NaN and inf are never values.
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True)


class Physics(_Model):
    """How pymunk treats touching disks (see docs/physics.md)."""

    contact: Literal["record", "solid"] = "record"
    #: solid mode: largest force (N, agent mass 1 kg) the drive joint may apply to make
    #: a body follow its commanded velocity; contacts are not force-limited, so they win.
    max_force: PositiveFloat = 10_000.0


class Sensor(_Model):
    """What each agent measures of the others (SPEC section 6)."""

    model: Literal["ideal", "raycast"] = "ideal"
    #: default sensing range (m); null means unlimited. Agents may override it.
    range: PositiveFloat | None = None
    #: standard deviation (rad) of Gaussian noise on the measured bearing (raycast only).
    bearing_noise: NonNegFloat = 0.0
    #: standard deviation (rad) of Gaussian noise on the subtended angle (raycast only).
    alpha_noise: NonNegFloat = 0.0
    #: sample-and-hold period (s); 0 senses every step.
    period: NonNegFloat = 0.0
    #: bisection depth for locating each tangent ray (raycast only).
    refine_depth: Annotated[int, Field(ge=1, le=60)] = 24
    #: how a neighbour's heading and turn rate are known: read from the sensed body, or
    #: estimated from successive sensed headings (finite difference over one sample).
    neighbour_rate: Literal["body", "estimate"] = "body"


class Recording(_Model):
    """What is kept in memory and written to trajectory.npz."""

    #: keep one sample every ``every`` steps (the final state is always kept).
    every: Annotated[int, Field(ge=1)] = 1
    #: ``full`` keeps the frames ``every`` selects; ``summary`` keeps only the first and
    #: the last frame, so memory does not grow with the duration (sweeps, huge runs).
    #: Contacts, monitors, switches and the exact minimum distance are kept either way.
    keep: Literal["full", "summary"] = "full"


class LeaderGains(_Model):
    """Gains of the leader law, Theorem thm:leader_guidance. Defaults are our choice."""

    k_r: PositiveFloat = 2.0
    alpha: Annotated[float, Field(gt=0, lt=1)] = 0.5
    k_phi: PositiveFloat = 3.0
    beta: Annotated[float, Field(gt=0, lt=1)] = 0.5
    #: |w| is saturated at this fraction of v when the law would need |w| >= v (SPEC 3).
    w_limit: Annotated[float, Field(gt=0, lt=1)] = 0.99


class FollowerGains(_Model):
    """Gains of the follower BLF law, Theorem thm:main_guidance. Defaults are our choice."""

    mu: PositiveFloat = 0.5
    kappa: PositiveFloat = 2.0
    eta: Annotated[float, Field(gt=0, le=math.pi)] = 1.0
    oplus: Annotated[float, Field(gt=1)] = 2.0
    #: formation phase offset (rad), the one free formation parameter (SPEC 5).
    e1_bar: float = 0.8
    #: null derives e2_bar from the equilibrium geometry; a number is used as given and
    #: `circnav check` reports whether it is consistent.
    e2_bar: float | None = None


class LeaderRadiusRule(_Model):
    """Proposition propo:leaders_less: R = r(0)/b + a*i or r(0)/b."""

    a: float
    b: PositiveFloat


class TurnLimits(_Model):
    """Optional |u| limit (rad/s) per role; null is the paper's unlimited law."""

    leader: PositiveFloat | None = None
    follower: PositiveFloat | None = None


class Monitors(_Model):
    """Thresholds of the runtime monitors."""

    #: |A_i| below this is logged as a singular follower command (A_i is dimensionless).
    singular_A: PositiveFloat = 1e-2


class Agent(_Model):
    """One agent: a disk of radius safety_radius moving at constant speed."""

    id: AgentId
    role: Literal["leader", "follower"]
    position: Vec2
    speed: PositiveFloat
    heading: float
    law: str = "paper"
    #: constant_turn law only: the turn rate (rad/s).
    turn_rate: float | None = None
    #: leaders: desired radius (m); null uses leader_radius_rule.
    radius: PositiveFloat | None = None
    #: leaders: direction of circulation.
    direction: Literal["ccw", "cw"] = "ccw"
    #: overrides of leader_gains / follower_gains for this agent.
    gains: dict[str, float | None] = Field(default_factory=dict)
    #: sensing range (m); null takes sensor.range.
    sensor_range: PositiveFloat | None = None
    #: |u| limit (rad/s); null takes max_turn_rate of the role.
    max_turn_rate: PositiveFloat | None = None


class Event(_Model):
    """An agent entering (``add``) or leaving (``remove``) at ``time``."""

    time: NonNegFloat
    add: Agent | None = None
    remove: AgentId | None = None


class Scenario(_Model):
    """A validated scenario. Build it with :func:`load_scenario`, not directly."""

    name: Annotated[str, Field(min_length=1)]
    description: str = ""
    seed: Annotated[int, Field(ge=0)] = 0
    duration: PositiveFloat
    dt: PositiveFloat
    target: Vec2 = Field(default_factory=lambda: [0.0, 0.0])
    safety_radius: PositiveFloat = 3.0
    topology: Literal["static", "nearest"] = "static"
    physics: Physics = Field(default_factory=Physics)
    sensor: Sensor = Field(default_factory=Sensor)
    recording: Recording = Field(default_factory=Recording)
    leader_gains: LeaderGains = Field(default_factory=LeaderGains)
    follower_gains: FollowerGains = Field(default_factory=FollowerGains)
    leader_radius_rule: LeaderRadiusRule | None = None
    max_turn_rate: TurnLimits = Field(default_factory=TurnLimits)
    monitors: Monitors = Field(default_factory=Monitors)
    agents: Annotated[list[Agent], Field(min_length=1)]
    events: list[Event] = Field(default_factory=list)

    @property
    def n_steps(self) -> int:
        """Number of steps; the last one may end exactly at ``duration``."""
        return max(1, math.ceil(self.duration / self.dt - 1e-9))

    @property
    def all_agents(self) -> list[Agent]:
        """Initial agents, then entering agents in event order."""
        return list(self.agents) + [e.add for e in self.events if e.add is not None]

    def digest(self) -> str:
        """SHA-256 of the validated content (stable across key order and comments)."""
        return hashlib.sha256(self.model_dump_json().encode()).hexdigest()

    def gains_for_role(self, role: str) -> LeaderGains | FollowerGains:
        """The top-level gains of ``role``."""
        return self.leader_gains if role == "leader" else self.follower_gains

    def gains_for(self, agent: Agent) -> LeaderGains | FollowerGains:
        """The agent's gains: its role's top-level gains with its own overrides.

        Overrides were validated at load, so re-validating cannot fail here.
        """
        base = self.gains_for_role(agent.role)
        if not agent.gains:
            return base
        return type(base).model_validate({**base.model_dump(), **agent.gains})


class Issue(NamedTuple):
    """One problem found in a scenario file."""

    path: str
    """Where it is, as a YAML path (``agents[1].speed``); empty for the whole file."""
    message: str
    """What is wrong, in words a scenario author can act on."""


class ScenarioError(ValueError):
    """A scenario file that cannot be run, with every problem found."""

    def __init__(self, issues: Sequence[Issue], source: str = "<scenario>") -> None:
        self.issues = list(issues)
        self.source = source
        lines = [f"{source}: {len(self.issues)} problem(s)"]
        lines += [f"  {i.path or '<file>'}: {i.message}" for i in self.issues]
        super().__init__("\n".join(lines))


# --------------------------------------------------------------------------- loading


class _StrictLoader(yaml.SafeLoader):
    """Safe YAML loader that refuses duplicate keys instead of keeping the last."""

    def construct_object(self, node: yaml.Node, deep: bool = False) -> Any:
        # PyYAML's constructors for explicit tags fail with bare IndexError, KeyError... on
        # values such as `!!float ""` or `!!bool x`: make those errors with a position.
        try:
            return super().construct_object(node, deep)
        except (ValueError, LookupError, AttributeError, TypeError):
            tag = str(node.tag).replace("tag:yaml.org,2002:", "!!")
            value = _short(node.value) if isinstance(node, yaml.ScalarNode) else node.id
            raise yaml.constructor.ConstructorError(
                None, None, f"cannot read {value} as {tag}", node.start_mark
            ) from None


def _construct_mapping(loader: _StrictLoader, node: yaml.MappingNode) -> dict[Any, Any]:
    loader.flatten_mapping(node)
    mapping: dict[Any, Any] = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        if not isinstance(key, str):
            # every key of a scenario is a name; `1:`, `null:` or `on:` is a slip (quote it)
            shown = f" {_short(key)}" if isinstance(key, int | float | bool | None) else ""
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


_StrictLoader.add_constructor(
    yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping  # type: ignore[arg-type]
)
# YAML 1.1 (PyYAML) reads `1e-3` and `1.0e3` as strings: it wants a dot and a signed
# exponent. Scenario authors write `dt: 1e-3`, so read YAML 1.2 floats as numbers too.
_StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def load_scenario(path: str | Path) -> Scenario:
    """Read, parse and validate a scenario file; raise :class:`ScenarioError`."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError([Issue("", f"cannot read file: {exc}")], str(p)) from None
    return parse_scenario(text, source=str(p))


def parse_scenario(text: str, source: str = "<scenario>") -> Scenario:
    """Parse YAML text and validate it as a scenario."""
    try:
        data = yaml.load(text, Loader=_StrictLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        what = exc.problem or exc.context or "invalid YAML"
        raise ScenarioError([Issue("", f"invalid YAML: {where}{what}")], source) from None
    except RecursionError:
        raise ScenarioError([Issue("", "invalid YAML: document nested too deeply")],
                            source) from None
    except (yaml.YAMLError, ValueError) as exc:
        raise ScenarioError([Issue("", f"invalid YAML: {exc}")], source) from None
    return scenario_from_mapping(data, source=source)


def scenario_from_mapping(data: object, source: str = "<scenario>") -> Scenario:
    """Validate an already-parsed document (a mapping) as a scenario."""
    if not isinstance(data, Mapping):
        kind = "empty" if data is None else type(data).__name__
        raise ScenarioError([Issue("", f"must be a mapping of keys, got {kind}")], source)
    fields = dict(data)
    try:
        scenario = Scenario.model_validate(fields)
    except ValidationError as exc:
        raise ScenarioError(_issues_from_pydantic(exc, fields), source) from None
    except RecursionError:
        raise ScenarioError([Issue("", "document nested too deeply")], source) from None
    issues = _semantic_issues(scenario)
    if issues:
        raise ScenarioError(issues, source)
    return scenario


# ------------------------------------------------------------------ error messages


def _format_path(loc: Sequence[int | str]) -> str:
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


def _allowed_keys(loc: Sequence[int | str]) -> list[str]:
    """Field names of the model found by walking ``loc`` from :class:`Scenario`."""
    models: list[type[BaseModel]] = [Scenario]
    for part in loc:
        if isinstance(part, int):
            continue
        nxt: list[type[BaseModel]] = []
        for model in models:
            field = model.model_fields.get(part)
            if field is not None:
                nxt += _unwrap_models(field.annotation)
        models = nxt
    return sorted({name for model in models for name in model.model_fields})


def _suggest(word: str, choices: Sequence[str]) -> str:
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


def _short(value: object, limit: int = 60) -> str:
    """``repr`` of a scalar, cut to ``limit`` characters; containers by type only.

    An alias bomb can make a value with billions of elements: never repr a container.
    """
    if not isinstance(value, str | int | float | bool | None):
        return type(value).__name__
    text = repr(value) if not isinstance(value, int) or abs(value) < 10**limit else "<huge int>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _issues_from_pydantic(exc: ValidationError, data: object = None) -> list[Issue]:
    """Issues at YAML paths; ``data`` is the validated input, to tell keys from tags."""
    issues: list[Issue] = []
    seen: set[tuple[str, str]] = set()
    for err in exc.errors():
        loc = _yaml_loc(data, err["loc"])
        kind = err["type"]
        if kind == "extra_forbidden":
            key = str(loc[-1])
            allowed = _allowed_keys(loc[:-1])
            msg = f"unknown key{_suggest(key, allowed)}"
            if allowed:
                msg += f" (allowed: {', '.join(allowed)})"
        elif kind == "literal_error":
            expected = (err.get("ctx") or {}).get("expected", "")
            msg = f"must be one of {expected}, got {_short(err.get('input'))}"
        elif kind in _MESSAGES:
            msg = _MESSAGES[kind].format(**(err.get("ctx") or {}))
            if kind == "float_type" and type(err.get("input")) is int:
                msg += " of magnitude below 1.8e308"  # an int too large for a float
            elif kind.endswith("_type") and kind != "model_type":
                msg += f", got {type(err.get('input')).__name__}"
        else:
            msg = err["msg"]
        path = _format_path(loc)
        if (path, msg) not in seen:  # union branches repeat the same complaint
            seen.add((path, msg))
            issues.append(Issue(path, msg))
    return issues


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
    return part in {"Agent", "float", "int", "none", "str", "list[float]", "constrained-int",
                    "constrained-float", "function-after[...]"} or part.startswith(
        ("function-", "constrained-", "list[", "dict[", "nullable[")
    )


# ------------------------------------------------------------------ semantic checks


def _semantic_issues(s: Scenario) -> list[Issue]:
    from .registry import LAWS  # late: the registry imports the laws, not the loader

    issues: list[Issue] = []
    steps = s.duration / s.dt  # inf for dt: 5e-324, where n_steps cannot be an int
    if not math.isfinite(steps) or s.n_steps > MAX_STEPS:
        shown = s.n_steps if math.isfinite(steps) else steps
        issues.append(Issue("dt", f"duration/dt = {shown} steps exceeds {MAX_STEPS}"))
    if s.dt > s.duration:
        issues.append(Issue("dt", f"must be <= duration ({s.duration})"))
    everyone = [(f"agents[{k}]", a) for k, a in enumerate(s.agents)]
    everyone += [(f"events[{k}].add", e.add) for k, e in enumerate(s.events) if e.add]
    if len(everyone) > MAX_AGENTS:
        issues.append(Issue("agents", f"{len(everyone)} agents exceed the limit {MAX_AGENTS}"))
        return issues
    ids: dict[int, str] = {}
    for path, a in everyone:
        if a.id in ids:
            issues.append(Issue(f"{path}.id", f"duplicate id {a.id} (also {ids[a.id]})"))
        else:
            ids[a.id] = path
        issues += _agent_issues(s, path, a, LAWS)
    issues += _overlap_issues(s.safety_radius, [(p, a) for p, a in everyone[: len(s.agents)]])
    issues += _event_issues(s, ids)
    return issues


def _agent_issues(s: Scenario, path: str, a: Agent, laws: Mapping[str, Any]) -> list[Issue]:
    issues: list[Issue] = []
    spec = laws.get(a.law)
    if spec is None:
        issues.append(Issue(f"{path}.law", f"unknown law {_short(a.law)}"
                            f"{_suggest(a.law, list(laws))}"
                            f" (known: {', '.join(sorted(laws))})"))
    else:
        if a.role not in spec.roles:
            issues.append(Issue(f"{path}.law", f"law {a.law!r} is for {'/'.join(spec.roles)},"
                                f" not {a.role}"))
        if spec.needs_turn_rate and a.turn_rate is None:
            issues.append(Issue(f"{path}.turn_rate", f"is required by law {a.law!r}"))
    gains_model = LeaderGains if a.role == "leader" else FollowerGains
    merged = {**s.gains_for_role(a.role).model_dump(), **a.gains}
    try:
        gains_model.model_validate(merged)
    except ValidationError as exc:
        for issue in _issues_from_pydantic(exc, merged):
            sub = issue.path
            msg = issue.message
            if not sub:
                continue
            if msg.startswith("unknown key"):
                allowed = sorted(gains_model.model_fields)
                msg = (f"unknown {a.role} gain{_suggest(sub, allowed)}"
                       f" (allowed: {', '.join(allowed)})")
            issues.append(Issue(f"{path}.gains.{sub}", msg))
    if a.role == "follower" and (a.radius is not None or a.direction != "ccw"):
        key = "radius" if a.radius is not None else "direction"
        issues.append(Issue(f"{path}.{key}", "applies to leaders only (a follower's radius and"
                            " direction follow from its out-neighbour)"))
    if (a.role == "leader" and a.law == "paper" and a.radius is None
            and s.leader_radius_rule is None):
        issues.append(Issue(f"{path}.radius", "a leader needs a radius, or set"
                            " leader_radius_rule"))
    return issues


#: At most this many overlapping pairs of starting disks are listed: n agents put at one
#: spot make n^2/2 pairs, and the first few say what is wrong. A choice.
MAX_OVERLAPS_LISTED = 20


def _overlap_issues(radius: float, placed: Sequence[tuple[str, Agent]]) -> list[Issue]:
    """Pairs of starting disks whose centres are closer than 2*radius, in agent order.

    Candidates come from a grid of square cells twice that wide, so a pair can only
    lie in neighbouring cells, and 20,000 agents take linear, not quadratic, time.
    Cells are computed exactly (fractions), so no coordinate is too large for them.
    """
    size = 2 * radius
    cell = Fraction(2 * size) if math.isfinite(2 * size) else None  # None: one cell

    def cell_of(v: float) -> int:
        return 0 if cell is None else math.floor(Fraction(v) / cell)

    grid: dict[tuple[int, int], list[int]] = {}
    issues: list[Issue] = []
    for j, (pb, b) in enumerate(placed):
        cx, cy = cell_of(b.position[0]), cell_of(b.position[1])
        near = sorted(i for dx in (-1, 0, 1) for dy in (-1, 0, 1)
                      for i in grid.get((cx + dx, cy + dy), ()))
        for i in near:
            pa, a = placed[i]
            d = math.dist(a.position, b.position)
            if d < size:
                issues.append(Issue(f"{pb}.position", f"disk overlaps {pa} (agent {a.id}): centres"
                                    f" {d:.3f} m apart < 2*safety_radius = {size} m"))
        if len(issues) > MAX_OVERLAPS_LISTED:
            del issues[MAX_OVERLAPS_LISTED:]
            issues.append(Issue("agents", f"more starting disks overlap; the first"
                                f" {MAX_OVERLAPS_LISTED} pairs are listed"))
            break
        grid.setdefault((cx, cy), []).append(j)
    return issues


def _event_issues(s: Scenario, ids: Mapping[int, str]) -> list[Issue]:
    issues: list[Issue] = []
    present = {a.id for a in s.agents}
    order = sorted(range(len(s.events)), key=lambda k: s.events[k].time)
    for k in order:
        e = s.events[k]
        path = f"events[{k}]"
        if e.time > s.duration:
            issues.append(Issue(f"{path}.time", f"{e.time} is after the end of the run"
                                f" (duration {s.duration})"))
        if (e.add is None) == (e.remove is None):
            issues.append(Issue(path, "needs exactly one of 'add' or 'remove'"))
            continue
        if e.remove is not None:
            if e.remove not in ids:
                issues.append(Issue(f"{path}.remove", f"unknown agent id {e.remove}"))
            elif e.remove not in present:
                issues.append(Issue(f"{path}.remove", f"agent {e.remove} is not present at"
                                    f" t = {e.time}"))
            present.discard(e.remove)
        elif e.add is not None:
            present.add(e.add.id)
    return issues

