"""Scenario files: the public YAML contract, validated before anything runs.

A scenario is loaded in three stages; every problem found is reported at once, with
the YAML path that holds it (``agents[1].speed: must be > 0``):

1. YAML syntax, with line and column, and duplicate mapping keys (PyYAML would
   silently keep the last one); a file larger than ``MAX_FILE_BYTES`` is not read;
2. structure and types, by pydantic models with ``extra="forbid"`` so a misspelt key
   is an error with a "did you mean" suggestion (a misspelt choice such as
   ``topology: nearst`` gets one too);
3. meaning (:mod:`circnav_phys.scenario.rules`): duplicate ids, overlapping starting
   disks, unknown law names, events outside ``[0, duration]``, removal of an unknown or
   absent agent, a duration that is not a whole number of steps, and numbers with which
   the physics would be meaningless. These run on every part that passed stage 2, so a
   file with type errors still gets its semantic problems in the same report. Whether
   an entering disk overlaps another one depends on where the others are at its entry
   time, so that is checked when the run applies the event.

Every key and default is documented in ``docs/scenario.md``.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal

from pydantic import BaseModel, Field, ValidationError

from ..laws.gains import FollowerGains, LeaderGains
from ..laws.registry import find_law, resolve_law_file
from ..laws.safety import backup_reach
from ..validation import (
    InputError,
    Issue,
    StrictModel,
    added,
    digest_exclude,
    error_locations,
    issues_from_pydantic,
    read_yaml,
    read_yaml_file,
)
from .actuation import Actuation, SpeedNoise, TurnLag
from .edit import apply_changes
from .obstacles import MAX_OBSTACLES, ObstacleSpec
from .rules import (
    MAX_AGENTS,
    MAX_LENGTH,
    MAX_OVERLAPS_LISTED,
    MAX_SPEED,
    MAX_STEPS,
    RESOLUTION,
    Parts,
    View,
    semantic_issues,
)
from .safety import SafetyFilter, describe

if TYPE_CHECKING:
    # A point [x, y] or a motion (circnav_phys.scenario.target); typed loosely until every reader
    # of Scenario.target handles motions (issue 15's integration into the world).
    TargetSpec = Any
else:
    from .target import TargetSpec

__all__ = [
    "MAX_AGENTS",
    "MAX_LENGTH",
    "MAX_OVERLAPS_LISTED",
    "MAX_SPEED",
    "MAX_STEPS",
    "RESOLUTION",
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

PositiveFloat = Annotated[float, Field(gt=0)]
NonNegFloat = Annotated[float, Field(ge=0)]
Vec2 = Annotated[list[float], Field(min_length=2, max_length=2)]
#: Agent ids are stored in int64 arrays (trajectory.npz ``ids``), so they must fit one.
AgentId = Annotated[int, Field(ge=0, le=2**63 - 1)]

_Model = StrictModel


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
    #: issue 15 (circnav_phys.scenario.delays): a law uses each measurement this long (s, whole
    #: steps) after it is taken; 0 is none.
    delay: NonNegFloat = added(0.0)
    #: the out-neighbour's turn rate's delay (s, whole steps; neighbour_rate body); null
    #: takes ``delay``.
    communication_delay: NonNegFloat | None = added(None)
    #: what the laws read before any measurement is ``delay`` old (t < delay; the paper
    #: is silent, circnav_phys.scenario.delays): ``hold``, nothing (every agent holds its
    #: command, 0 at the start: it flies straight) or ``first_reading``, the readings
    #: taken at t = 0 (the inputs are X(max(t - delay, 0))).
    delay_start: Literal["hold", "first_reading"] = added("hold")


class Recording(_Model):
    """What is kept in memory and written to trajectory.npz."""

    #: keep one sample every ``every`` steps (the final state is always kept).
    every: Annotated[int, Field(ge=1)] = 1
    #: ``full`` keeps the frames ``every`` selects; ``summary`` keeps only the first and
    #: the last frame, so memory does not grow with the duration (sweeps, huge runs).
    #: Contacts, monitors, switches and the exact minimum distance are kept either way.
    keep: Literal["full", "summary"] = "full"
    #: the last ``tail`` seconds are also kept, sampled every ``tail_every`` seconds, with
    #: each follower's A and V (the evidence a convergence judgement needs, whatever
    #: ``keep`` is); 0 keeps none.
    tail: NonNegFloat = added(5.0)
    tail_every: PositiveFloat = added(0.05)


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
    #: issue 21: the radius (m, about the target) the convergence judgement holds this
    #: agent to, overriding its law's objective (the paper's rule for ``law: paper``);
    #: null takes the law's. It changes no law: a leader's law circles ``radius``.
    desired_radius: PositiveFloat | None = added(None)
    #: leaders: direction of circulation.
    direction: Literal["ccw", "cw"] = "ccw"
    #: overrides of leader_gains / follower_gains for this agent.
    gains: dict[str, float | None] = Field(default_factory=dict)
    #: sensing range (m); null takes sensor.range.
    sensor_range: PositiveFloat | None = None
    #: |u| limit (rad/s); null takes max_turn_rate of the role.
    max_turn_rate: PositiveFloat | None = None
    #: issue 15 (circnav_phys.scenario.actuation): turn-rate lag tau (s); null takes actuation's.
    turn_lag: TurnLag | None = added(None)
    #: speed noise sd (fraction of the speed); null takes actuation's.
    speed_noise: SpeedNoise | None = added(None)
    #: issue 14 (circnav_phys.laws.safety): this agent's safety filter; null takes ``safety``.
    safety: SafetyFilter | None = added(None)


class Event(_Model):
    """An agent entering (``add``) or leaving (``remove``) at ``time``."""

    time: NonNegFloat
    add: Agent | None = None
    remove: AgentId | None = None


class Scenario(_Model):
    """A validated scenario: frozen, and every way to make one validates it as a file is.

    Build it with :func:`load_scenario` or :meth:`from_dict`; change it with
    :meth:`with_` (or ``model_copy(update=...)``), which validates the copy again, so an
    invalid scenario is refused with the loader's messages instead of being run.
    ``Scenario(**fields)`` checks types only; :func:`circnav_phys.run` validates again.
    """

    name: Annotated[str, Field(min_length=1)]
    description: str = ""
    seed: Annotated[int, Field(ge=0)] = 0
    duration: PositiveFloat
    dt: PositiveFloat
    target: TargetSpec = Field(default_factory=lambda: [0.0, 0.0])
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
    #: issue 15 (circnav_phys.scenario.obstacles): static circles, walls and convex polygons.
    obstacles: Annotated[list[ObstacleSpec], Field(max_length=MAX_OBSTACLES)] = added(
        default_factory=list)
    #: issue 15 (circnav_phys.scenario.actuation): turn-rate lag and speed noise of every agent.
    actuation: Actuation = added(default_factory=Actuation)
    #: issue 14 (circnav_phys.laws.safety): the safety filter of every agent (docs/safety.md).
    safety: SafetyFilter = added(default_factory=SafetyFilter)

    @property
    def n_steps(self) -> int:
        """Number of steps: duration is a whole number of them (validated), so the run
        ends at ``n_steps * dt``, which is ``duration`` up to rounding."""
        return max(1, round(self.duration / self.dt))

    @property
    def all_agents(self) -> list[Agent]:
        """Initial agents, then entering agents in event order."""
        return list(self.agents) + [e.add for e in self.events if e.add is not None]

    def digest(self) -> str:
        """SHA-256 of the validated content (stable across key order and comments; a
        field added to the format later is left out while at its default, so a file
        keeps the digest it had before that field existed)."""
        return hashlib.sha256(self.model_dump_json(exclude=digest_exclude(self)).encode()
                              ).hexdigest()

    def safety_for(self, agent: Agent) -> SafetyFilter:
        """The agent's safety filter: its own ``safety``, else the scenario's."""
        return agent.safety if agent.safety is not None else self.safety

    def safety_view(self, agent: Agent) -> float | None:
        """The distance (m) within which the agent's backup filter takes neighbours into
        account (``safety.range``), None for its sensor's sightings. ``auto``: the
        backup's reach for the scenario's two fastest agents (laws.safety.backup_reach,
        with the agent's W and barrier radius) plus the distance they close in one step,
        so that a pair's first step in view has h >= 0 (issue 22)."""
        f = self.safety_for(agent)
        if f.range != "auto":
            return f.range
        v = sorted((a.speed for a in self.all_agents), reverse=True)[:2] + [0.0]
        w = f.turn_rate or agent.max_turn_rate or getattr(self.max_turn_rate, agent.role)
        return (backup_reach(v[0], v[1], w, 2 * self.safety_radius * (1 + f.margin))
                + (v[0] + v[1]) * self.dt)

    def configuration(self) -> str:
        """Which laws and safety filters the run's agents (entering ones included) have,
        in the words every report uses: ``law paper``, ``law paper + safety cbf (...)``,
        joined with "; " when agents differ (safety_settings.describe)."""
        return "; ".join(sorted({describe(a.law, self.safety_for(a))
                                 for a in self.all_agents}))

    def gains_for_role(self, role: str) -> LeaderGains | FollowerGains:
        """The top-level gains of ``role``."""
        return self.leader_gains if role == "leader" else self.follower_gains

    def gains_for(self, agent: Agent) -> LeaderGains | FollowerGains | Any:
        """The agent's gains: its law's own gains model with its ``gains`` mapping (a
        user's pydantic model: ``Any`` to the type checker), or for a law without one,
        its role's top-level gains with its overrides.

        Overrides were validated at load, so re-validating cannot fail here.
        """
        law = find_law(agent.law)[0]
        if law is not None and law.gains is not None:
            return law.gains.model_validate(dict(agent.gains))
        base = self.gains_for_role(agent.role)
        if not agent.gains:
            return base
        return type(base).model_validate({**base.model_dump(), **agent.gains})

    # -------------------------------------------------------------- validated copies

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = "<scenario>") -> Scenario:
        """Validate a mapping (a parsed file) exactly as ``circnav run`` validates a file:
        raises :class:`ScenarioError` with every problem at its YAML path."""
        return scenario_from_mapping(data, source=source)

    @classmethod
    def model_validate(cls, obj: Any, **options: Any) -> Scenario:
        """The loader's validation, types and meaning (:meth:`from_dict`); pydantic's
        options do not apply (the file format fixes them)."""
        _no_options("model_validate", options)
        return scenario_from_mapping(obj, source="Scenario.model_validate")

    @classmethod
    def model_validate_json(cls, json_data: str | bytes | bytearray,
                            **options: Any) -> Scenario:
        """JSON text validated as :meth:`model_validate` validates a mapping."""
        _no_options("model_validate_json", options)
        source = "Scenario.model_validate_json"
        try:
            data = json.loads(json_data)
        except ValueError as exc:
            raise ScenarioError([Issue("", f"invalid JSON: {exc}")], source) from None
        return scenario_from_mapping(data, source=source)

    def with_(self, changes: Mapping[str, Any] | None = None, /, **fields: Any) -> Scenario:
        """A validated copy with ``fields`` (top-level keys: ``dt=0.002``) and ``changes``
        (YAML paths: ``{"agents[1].heading": 0.3}``) set; raises :class:`ScenarioError`,
        with the loader's messages, if the copy is not a valid scenario."""
        return self._edited({**(changes or {}), **fields}, "Scenario.with_")

    def model_copy(self, *, update: Mapping[str, Any] | None = None,
                   deep: bool = False) -> Scenario:
        """pydantic's copy; with ``update``, validated again as :meth:`with_` validates
        (an update must not make a scenario that no file could be)."""
        if not update:
            return super().model_copy(deep=deep)
        return self._edited(update, "Scenario.model_copy")

    def _edited(self, changes: Mapping[str, Any], source: str) -> Scenario:
        data = self.model_dump()
        issues = apply_changes(data, changes, Scenario)
        if issues:
            raise ScenarioError(issues, source)
        return scenario_from_mapping(data, source=source)


def _no_options(method: str, options: Mapping[str, Any]) -> None:
    given = [k for k, v in options.items() if v is not None]
    if given:
        raise TypeError(f"Scenario.{method} takes no options ({', '.join(given)}): a"
                        " scenario is validated as a file is")


class ScenarioError(InputError):
    """A scenario file that cannot be run, with every problem found (``.issues``)."""


def load_scenario(path: str | Path) -> Scenario:
    """Read, parse and validate a scenario file; raise :class:`ScenarioError`."""
    p = Path(path)
    data = read_yaml_file(p, ScenarioError)
    if isinstance(data, Mapping) and "base" in data and "agents" not in data:
        # a sweep file: one line saying so, not one "unknown key" per sweep key
        raise ScenarioError([Issue("", f"this is a sweep file (it names a base scenario and"
                                   f" no agents): run it with `circnav sweep {p} --out"
                                   " DIR`")], str(p))
    return scenario_from_mapping(_laws_beside(data, p.parent), source=str(p))


def _laws_beside(data: object, base: Path) -> object:
    """``data`` with every law named by a relative file (``law: "./mylaw.py:fn"``) made
    absolute against ``base``, the scenario file's directory, so a law beside its
    scenario needs no PYTHONPATH; anything else is left for the validation to judge."""
    if not isinstance(data, Mapping):
        return data
    out = dict(data)
    agents = out.get("agents")
    if isinstance(agents, list):
        out["agents"] = [_law_beside(a, base) for a in agents]
    events = out.get("events")
    if isinstance(events, list):
        out["events"] = [{**e, "add": _law_beside(e["add"], base)}
                         if isinstance(e, Mapping) and "add" in e else e for e in events]
    return out


def _law_beside(agent: object, base: Path) -> object:
    if isinstance(agent, Mapping) and "law" in agent:
        return {**agent, "law": resolve_law_file(agent["law"], base)}
    return agent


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
        scenario = super(Scenario, Scenario).model_validate(fields)  # types (stage 2)
    except ValidationError as exc:
        issues = issues_from_pydantic(exc, fields, Scenario)
        issues += semantic_issues(_parsed_parts(fields, error_locations(exc, fields)))
        raise ScenarioError(issues, source) from None
    except RecursionError:
        raise ScenarioError([Issue("", "document nested too deeply")], source) from None
    issues = semantic_issues(_parts(scenario))
    if issues:
        raise ScenarioError(issues, source)
    return scenario


# ------------------------------------------------------------------ views for the rules


def _view(model: BaseModel) -> dict[str, Any]:
    return {name: getattr(model, name) for name in type(model).model_fields}


def _parts(s: Scenario) -> Parts:
    """The complete views of a valid scenario."""
    events = [(f"events[{k}]", {**_view(e), "add": None if e.add is None else _view(e.add)})
              for k, e in enumerate(s.events)]
    return Parts(top=_view(s), agents=[(f"agents[{k}]", _view(a))
                                       for k, a in enumerate(s.agents)], events=events)


Loc = tuple[int | str, ...]


def _touches(bad: Sequence[Loc], loc: Loc) -> bool:
    """Whether an error lies at, inside or above ``loc``."""
    return any(err[:len(loc)] == loc or loc[:len(err)] == err for err in bad)


def _partial_view(model: type[BaseModel], raw: object, loc: Loc, bad: Sequence[Loc]) -> View:
    """The fields of ``raw`` (validated as ``model`` at ``loc``) that had no error, and the
    defaults of those it left out; empty if ``raw`` is not a mapping.

    A field without an error holds a value of its declared type (strict mode), so
    the raw value is what validation would have produced, up to int -> float.
    """
    if not isinstance(raw, Mapping):
        return {}
    view: dict[str, Any] = {}
    for name, info in model.model_fields.items():
        if _touches(bad, (*loc, name)):
            continue
        if name in raw:
            view[name] = raw[name]
        elif not info.is_required():
            view[name] = info.get_default(call_default_factory=True)
    return view


def _parsed_parts(data: Mapping[str, Any], bad: Sequence[Loc]) -> Parts:
    """The views of what did parse of a document that failed validation."""
    top: dict[str, Any] = {}
    for name, info in Scenario.model_fields.items():
        if name in ("agents", "events") or _touches(bad, (name,)):
            continue
        model = _model_of(info.annotation)
        if name not in data:
            top[name] = info.get_default(call_default_factory=True)
        elif model is not None and data[name] is not None:
            top[name] = model.model_validate(data[name])  # no error here: it validates
        else:
            top[name] = data[name]
    agents_raw = data.get("agents")
    agents = [(f"agents[{k}]", _partial_view(Agent, raw, ("agents", k), bad))
              for k, raw in enumerate(agents_raw if isinstance(agents_raw, list) else [])]
    events: list[tuple[str, View]] = []
    events_raw = data.get("events")
    for k, raw in enumerate(events_raw if isinstance(events_raw, list) else []):
        view = dict(_partial_view(Event, raw, ("events", k), bad))
        if isinstance(view.get("add"), Mapping):
            view["add"] = _partial_view(Agent, view["add"], ("events", k, "add"), bad)
        events.append((f"events[{k}]", view))
    return Parts(top=top, agents=agents, events=events)


def _model_of(annotation: Any) -> type[BaseModel] | None:
    """The model class of a field typed ``Model`` or ``Model | None``."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in getattr(annotation, "__args__", ()):
        if isinstance(arg, type) and issubclass(arg, BaseModel):
            return arg
    return None
