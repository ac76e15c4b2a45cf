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

import hashlib
import math
from collections.abc import Mapping, Sequence
from fractions import Fraction
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from .validation import (
    InputError,
    Issue,
    issues_from_pydantic,
    read_yaml,
    read_yaml_file,
    short,
    suggest,
)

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
    #: coarse rays cast across each candidate disk's angular footprint before the edges
    #: are bisected (raycast only); rays per visible neighbour = rays + 2 * refine_depth.
    rays: Annotated[int, Field(ge=1, le=64)] = 7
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


class ScenarioError(InputError):
    """A scenario file that cannot be run, with every problem found (``.issues``)."""


def load_scenario(path: str | Path) -> Scenario:
    """Read, parse and validate a scenario file; raise :class:`ScenarioError`."""
    p = Path(path)
    return scenario_from_mapping(read_yaml_file(p, ScenarioError), source=str(p))


def parse_scenario(text: str, source: str = "<scenario>") -> Scenario:
    """Parse YAML text and validate it as a scenario."""
    return scenario_from_mapping(read_yaml(text, source, ScenarioError), source=source)


def scenario_from_mapping(data: object, source: str = "<scenario>") -> Scenario:
    """Validate an already-parsed document (a mapping) as a scenario."""
    if not isinstance(data, Mapping):
        kind = "empty" if data is None else type(data).__name__
        raise ScenarioError([Issue("", f"must be a mapping of keys, got {kind}")], source)
    fields = dict(data)
    try:
        scenario = Scenario.model_validate(fields)
    except ValidationError as exc:
        raise ScenarioError(issues_from_pydantic(exc, fields, Scenario), source) from None
    except RecursionError:
        raise ScenarioError([Issue("", "document nested too deeply")], source) from None
    issues = _semantic_issues(scenario)
    if issues:
        raise ScenarioError(issues, source)
    return scenario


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
        issues.append(Issue(f"{path}.law", f"unknown law {short(a.law)}"
                            f"{suggest(a.law, list(laws))}"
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
        for issue in issues_from_pydantic(exc, merged, Scenario):
            sub = issue.path
            msg = issue.message
            if not sub:
                continue
            if msg.startswith("unknown key"):
                allowed = sorted(gains_model.model_fields)
                msg = (f"unknown {a.role} gain{suggest(sub, allowed)}"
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

