"""Measure the published law past the paper's assumptions and write docs/beyond.md.

Issue 15's four axes, each a sweep of Case 1's admissible variant with its followers'
starts perturbed (scenarios/sweeps/beyond_*.yaml): a sensing delay (0-100 ms), a pillar
placed across the agents' circles (its distance from the target, 0-18 m), a moving
target (0-5 m/s) and a lagging turn rate (0-50 ms). For each: the safe-convergence rate
against the level with 95 % Wilson intervals (circnav_phys.sweep.stats), the outcomes,
and one example run drawn (docs/beyond/<axis>/). Every number in the report is produced
here; nothing is typed by hand.

    python tools/beyond_report.py            # run everything, write the report and figures
    python tools/beyond_report.py --check    # rerun, fail (exit 1) if the report is stale
    python tools/beyond_report.py --only turn_lag   # rerun one axis, rewrite its section

The lag axis also runs its two controls (issue 21): the same sweep with the lag started
from rest (``beyond_turn_lag_rest.yaml``), and no lag with the followers' headings shifted
by -tau u(0) (``beyond_turn_lag_shift.yaml``).

The sweeps run into a fresh temporary directory (``--keep DIR`` keeps them there
instead; a kept directory resumes, so ``--check`` always uses a fresh one), on a local
process pool (``--workers``, default: all cores). Before sweeping, each feature is probed
with a one-second run: a world that ignores the setting (issue 15 not yet integrated)
is refused rather than reported as unaffected.
"""

from __future__ import annotations

import argparse
import copy
import difflib
import math
import shutil
import sys
import tempfile
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from circnav_phys.sweep.spec import OUTCOMES, RUN_OUTCOMES  # noqa: E402
from circnav_phys.sweep.stats import rate  # noqa: E402

REPORT = ROOT / "docs" / "beyond.md"
FIGURES = ROOT / "docs" / "beyond"
BASE = ROOT / "scenarios" / "paper" / "case1_admissible.yaml"
SWEEPS = ROOT / "scenarios" / "sweeps"
EXAMPLE_FIGURES = {"overview.png", "interaction_graph.png"}


@dataclass(frozen=True)
class Feature:
    """One axis of the report: its sweep, how its level is shown, and its example."""

    key: str
    """Directory name under docs/beyond/ and the sweep file's suffix."""
    title: str
    param: str
    """The sweep's varied path (its rows' ``param:`` column)."""
    label: str
    """The level's name and unit in the table."""
    scale: float
    """Level as shown = level x scale (e.g. s -> ms)."""
    example: Mapping[str, Any]
    """Changes to the base scenario for the example run (top-level keys, merged)."""
    example_words: str


FEATURES = (
    Feature("delay", "Sensing delay", "sensor.delay", "delay (ms)", 1000.0,
            {"sensor": {"delay": 0.05}}, "sensor.delay = 50 ms"),
    Feature("obstacle", "An obstacle across the circle", "obstacles[0].centre[1]",
            "pillar's distance from the target (m)", 1.0,
            {"obstacles": [{"shape": "circle", "centre": [0.0, 8.0], "radius": 1.0,
                            "name": "pillar"}]},
            "a pillar of radius 1 m at (0, 8) m, across the leader's circle"),
    Feature("target_speed", "A moving target", "target.speed", "target speed (m/s)", 1.0,
            {"target": {"motion": "linear", "start": [0.0, 0.0], "speed": 2.0,
                        "heading": 0.0}}, "the target moving along +x at 2 m/s"),
    Feature("turn_lag", "A lagging turn rate", "actuation.turn_lag", "turn-rate lag tau (ms)",
            1000.0, {"actuation": {"turn_lag": 0.02}}, "actuation.turn_lag = 20 ms"),
)


# ------------------------------------------------------------------ tables (pure)


def _level_key(v: Any) -> tuple[int, Any]:
    return (0, v) if isinstance(v, int | float) and not isinstance(v, bool) else (1, str(v))


def axis_table(rows: Sequence[Mapping[str, Any]], param: str) -> list[dict[str, Any]]:
    """Per level of ``param`` (ascending): the success rate with its 95 % Wilson interval
    (:func:`circnav_phys.sweep.stats.rate`: converging among the runs) and the count
    of every outcome."""
    column = f"param:{param}"
    levels = sorted({r[column] for r in rows}, key=_level_key)
    table = []
    for level in levels:
        at = [r for r in rows if r[column] == level]
        counts = {o: sum(r["outcome"] == o for r in at) for o in OUTCOMES}
        table.append({"level": level, **rate(at), "counts": counts})
    return table


def _pct(v: float | None) -> str:
    return "—" if v is None else f"{100 * v:.0f} %"


def _interval(ci: Sequence[float | None]) -> str:
    return "—" if ci[0] is None or ci[1] is None else f"[{_pct(ci[0])}, {_pct(ci[1])}]"


def _level(v: Any, scale: float) -> str:
    return f"{v * scale:g}" if isinstance(v, int | float) else str(v)


def table_lines(table: Sequence[Mapping[str, Any]], feature: Feature) -> list[str]:
    """The markdown table of :func:`axis_table`."""
    head = (f"| {feature.label} | runs | converging | rate | 95 % interval | contact |"
            " singular passage | slow escape | not converged | diverged | not run |")
    lines = [head, "| " + " | ".join(["---"] * 11) + " |"]
    for row in table:
        c = row["counts"]
        lines.append(f"| {_level(row['level'], feature.scale)} | {row['n']} |"
                     f" {row['converging']} | {_pct(row['rate'])} |"
                     f" {_interval(row['ci95'])} | {c['contact']} | {c['singular_passage']} |"
                     f" {c['slow_escape']} | {c['not_converged']} | {c['diverged']} |"
                     f" {row['not_run']} |")
    return lines


def reading(table: Sequence[Mapping[str, Any]], feature: Feature) -> str:
    """What the table says, computed: the rate at the first and last levels, and the
    first level whose interval lies wholly below the first level's (a drop the samples
    resolve), or that none does."""
    if not table:
        return "No samples."
    first, last = table[0], table[-1]
    words = (f"At {feature.label.split(' (')[0]} {_level(first['level'], feature.scale)}"
             f" the rate is {_pct(first['rate'])} {_interval(first['ci95'])}; at"
             f" {_level(last['level'], feature.scale)}, {_pct(last['rate'])}"
             f" {_interval(last['ci95'])}.")
    lo0 = first["ci95"][0]
    below = [r for r in table[1:] if lo0 is not None and r["ci95"][1] is not None
             and r["ci95"][1] < lo0]
    if below:
        words += (f" The first level whose interval lies wholly below the first level's"
                  f" is {_level(below[0]['level'], feature.scale)}.")
    else:
        words += " No level's interval lies wholly below the first level's."
    return words


def _example_lines(feature: Feature, ex: Mapping[str, Any]) -> list[str]:
    first = ex["first_contact"]
    contact = (f"{ex['contacts']} contact(s), the first at t = {first['start']:.4g} s"
               f" ({first['who']})" if first else "no contact")
    return [f"Example: Case 1's admissible start (unperturbed) with {feature.example_words}:"
            f" status `{ex['status']}`, {contact}; largest final radius error"
            f" {ex['radius_error']}, largest follower turn-rate error {ex['sync_error']}."
            f" Verdict: `{ex['verdict']}`.", "",
            f"![{feature.title}](beyond/{feature.key}/overview.png)", "",
            f"Interaction graph at t = 0: [interaction_graph.png](beyond/{feature.key}/"
            "interaction_graph.png); safe-convergence rate against the level:"
            f" [basin.png](beyond/{feature.key}/basin.png).", ""]


#: The lag axis's controls (issue 21): (sweep file suffix, its varied path, the level's
#: label and scale, what the table shows).
LAG_CONTROLS = (
    ("turn_lag_rest", "actuation.turn_lag", "turn-rate lag tau (ms), from rest", 1000.0),
    ("turn_lag_shift", "perturb_heading.offset", "heading shift, no lag (mrad)", 1000.0),
)


#: The delay axis's control (branch h28d): the same samples with the laws reading t = 0's
#: readings until one is a delay old (``sensor.delay_start: first_reading``; the axis's own
#: sweep is ``hold``, the default).
DELAY_CONTROLS = (("delay_first", "sensor.delay", "delay (ms), first_reading", 1000.0),)
#: Each axis's control sweeps (``beyond_<key>.yaml``), run after the axis's own.
CONTROLS = {"turn_lag": LAG_CONTROLS, "delay": DELAY_CONTROLS}


def first_contacts(rows: Sequence[Mapping[str, Any]], param: str) -> dict[Any, float | None]:
    """Per level of ``param``: the median first-contact time (s) of its runs that had a
    contact (None: none had)."""
    import statistics

    column = f"param:{param}"
    out: dict[Any, float | None] = {}
    for level in sorted({r[column] for r in rows}, key=_level_key):
        times = [r["first_contact_time"] for r in rows if r[column] == level
                 and r["outcome"] == "contact" and r.get("first_contact_time") is not None]
        out[level] = statistics.median(times) if times else None
    return out


def _seconds(v: float | None) -> str:
    return "—" if v is None else f"{v:.2f}"


def _delay_lines(res: Mapping[str, Any], feature: Feature) -> list[str]:
    """The delay section's two starts side by side (``sensor.delay_start``) and what they
    say, computed."""
    control = (res.get("controls") or {}).get("delay_first")
    if not control:
        return []
    hold = {row["level"]: row for row in res["table"]}
    alt = {row["level"]: row for row in control["table"]}
    t_hold, t_alt = res.get("first_contacts", {}), control.get("first_contacts", {})
    start = res.get("start_up")
    flight = ""
    if start:
        d, v, w = start["delay"], start["speed"], start["omega"]
        flight = (f" (at {_level(d, feature.scale)} ms the fastest agent, at {v:g} m/s,"
                  f" flies {v * d:.2g} m straight while the formation would turn"
                  f" {w * d:.2g} rad at {w:g} rad/s)")
    lines = ["### Before a delay has passed (`sensor.delay_start`)", "",
             "For the first d of a run no measurement is d old, and the paper does not say"
             " what the law does then. The table above is `hold` (the default): nothing is"
             " read, so every agent holds its command, 0 at t = 0, and the formation flies"
             f" straight for d{flight}; at t = d each agent's heading is still where its"
             " t = 0 reading left it. The same samples with `sensor.delay_start:"
             f" first_reading` (`{control['sweep']}`: the same design and seed, so sample i"
             " starts identically in both"
             + ("" if _runs(control["table"]) == _runs(res["table"]) else
                "; it runs a balanced prefix of them")
             + "): the laws read t = 0's readings until one is d old, so the first command"
             " is the undelayed law's and the formation turns on. Neither is the"
             " formation's own history (turning rigidly, its readings of d ago are its"
             " present ones turned back by omega d: docs/convergence.md).", "",
             "| delay (ms) | hold: rate | 95 % interval | contact | singular passage |"
             " median first contact (s) | first_reading: rate | 95 % interval | contact |"
             " singular passage | median first contact (s) |",
             "| " + " | ".join(["---"] * 11) + " |"]
    for level in sorted(set(hold) | set(alt), key=_level_key):
        cells = []
        for row, times in ((hold.get(level), t_hold), (alt.get(level), t_alt)):
            cells += ([_pct(row["rate"]), _interval(row["ci95"]),
                       str(row["counts"]["contact"]), str(row["counts"]["singular_passage"]),
                       _seconds(times.get(level))] if row else ["—"] * 5)
        lines.append(f"| {_level(level, feature.scale)} | " + " | ".join(cells) + " |")
    delayed = [lv for lv in sorted(set(hold) & set(alt), key=_level_key) if lv]
    if not delayed:
        return [*lines, ""]
    lo, hi = (_level(delayed[0], feature.scale), _level(delayed[-1], feature.scale))
    apart = [lv for lv in delayed
             if hold[lv]["ci95"][0] is not None and alt[lv]["ci95"][0] is not None
             and (hold[lv]["ci95"][1] < alt[lv]["ci95"][0]
                  or alt[lv]["ci95"][1] < hold[lv]["ci95"][0])]
    if all(hold[lv]["converging"] == 0 == alt[lv]["converging"] for lv in delayed):
        failed = all(t[lv]["counts"]["contact"] + t[lv]["counts"]["singular_passage"]
                     == t[lv]["n"] for t in (hold, alt) for lv in delayed)
        words = (f"At every delay from {lo} to {hi} ms neither start converges safely: the"
                 " rows' 0 % does not rest on the start-up"
                 + (", and every run ends in a contact or a singular passage, so it is not"
                    " only the judgement's (from about 1 ms the delayed step has no stable"
                    " collision-free formation: docs/convergence.md)." if failed else "."))
    elif not apart:
        words = ("The rates' intervals overlap at every delay: the samples do not resolve an"
                 " effect of the start-up on the rate.")
    else:
        words = (f"At {', '.join(_level(lv, feature.scale) for lv in apart)} ms the"
                 " intervals do not overlap: the start-up changes the rate there.")
    if 0.0 in hold and 0.0 in alt and hold[0.0]["counts"] == alt[0.0]["counts"]:
        words += " At delay 0 the two give the same outcomes (the setting has no effect there)."
    changed = [lv for lv in delayed if any(
        hold[lv]["counts"][o] != alt[lv]["counts"][o] for o in ("contact", "singular_passage"))]
    if changed:
        words += (" What the start changes is how the runs fail: " + "; ".join(
            f"{_level(lv, feature.scale)} ms, {hold[lv]['counts']['contact']} contacts and"
            f" {hold[lv]['counts']['singular_passage']} singular passages with hold,"
            f" {alt[lv]['counts']['contact']} and {alt[lv]['counts']['singular_passage']}"
            " with first_reading" for lv in changed) + ".")
    return [*lines, "", words + " (The outcomes do not depend on the machine's load.)", ""]


#: The lag's oscillation control (issue 21): single runs of Case 1's admissible start
#: (unperturbed), the lag started at the first command: (tau s, dt s, leader law,
#: duration s). The levels around the sweep's 30 ms at the sweeps' dt; the same 30 ms for
#: twice as long (the horizon), with the leader on constant_turn (is it the leader law's
#: loop?) and at half the step (is the onset the step's?).
LAG_OSCILLATION = (
    (0.02, 0.001, "paper", 20.0), (0.025, 0.001, "paper", 20.0),
    (0.0275, 0.001, "paper", 20.0), (0.03, 0.001, "paper", 20.0),
    (0.03, 0.001, "paper", 40.0), (0.03, 0.001, "constant_turn", 20.0),
    (0.02, 0.0005, "paper", 20.0), (0.025, 0.0005, "paper", 20.0),
)
#: rad/s: a turn rate whose peak-to-peak about its least-squares line over a run's last
#: 5 s exceeds this oscillates (*choice*: ten times the largest a settling run of these
#: keeps, 1.4e-4 rad/s, measured).
OSCILLATING = 1e-3


def lag_oscillation(simulate: Callable[[Any], Any], scenario_from_mapping: Callable[[Any], Any],
                    runs: Sequence[tuple[float, float, str, float]] = LAG_OSCILLATION
                    ) -> list[dict[str, Any]]:
    """Per run of ``runs``: each agent's turn rate u over the last 5 s, its peak-to-peak
    about its least-squares line (rad/s), and the leader's strongest frequency above 1 Hz."""
    import numpy as np

    out = []
    for tau, dt, leader, duration in runs:
        data = _base()
        data.update(duration=duration, dt=dt, actuation={"turn_lag": tau})
        if leader != "paper":
            data["agents"][0].update(law=leader, turn_rate=3.5)  # its circle, exactly
        r = simulate(scenario_from_mapping(data))
        last = r.t >= r.t[-1] - 5.0 - 1e-9
        t = r.t[last]
        p2p = []
        for k in range(r.u.shape[1]):
            u = r.u[last, k]
            u = u - np.polyval(np.polyfit(t, u, 1), t)
            p2p.append(float(u.max() - u.min()))
        u0 = r.u[last, 0] - np.polyval(np.polyfit(t, r.u[last, 0], 1), t)
        f = np.fft.rfftfreq(len(u0), d=float(t[1] - t[0]))
        spectrum = np.abs(np.fft.rfft(u0))
        out.append({"tau": tau, "dt": dt, "leader": leader, "duration": duration,
                    "window": [float(t[0]), float(t[-1])], "p2p": p2p,
                    "hz": float(f[f > 1.0][np.argmax(spectrum[f > 1.0])]),
                    "contacts": len(r.contacts)})
    return out


def heading_behind(simulate: Callable[[Any], Any], scenario_from_mapping: Callable[[Any], Any],
                   tau: float = 0.005) -> dict[str, Any]:
    """Issue 21's explanation, measured: Case 1's admissible start with a lag of ``tau``
    from rest and from the first command, each agent's heading difference (rad, rest minus
    first command) at t = 10 tau, beside tau u(0) (u(0): the first command)."""
    import numpy as np

    def run(start: str) -> Any:
        data = _base()
        data.update(duration=10 * tau, actuation={"turn_lag": tau, "turn_lag_start": start})
        return simulate(scenario_from_mapping(data))

    rest, first = run("rest"), run("first_command")
    shift = np.angle(np.exp(1j * (rest.gamma[-1] - first.gamma[-1])))
    return {"tau": tau, "t": float(first.t[-1]), "ids": [int(i) for i in first.ids],
            "shift": [float(v) for v in shift],
            "predicted": [float(tau * u) for u in first.u[0]]}


def _osc_lines(runs: Sequence[Mapping[str, Any]]) -> list[str]:
    """The oscillation control's table and its reading, computed."""
    if not runs:
        return []
    lines = ["### Does a lag of about 30 ms make the loop oscillate? (issue 21)", "",
             "Single runs of Case 1's admissible start (unperturbed), the lag from the first"
             " command; each agent's turn rate u over the run's last 5 s, its peak-to-peak"
             " about its least-squares line (a settling rate's slow drift taken out) and the"
             " leader's strongest frequency above 1 Hz:", "",
             "| tau (ms) | dt (ms) | leader's law | window (s) | leader: u peak-to-peak"
             " (rad/s) | at (Hz) | followers: largest u peak-to-peak (rad/s) | contacts |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for o in runs:
        hz = f"{o['hz']:.3g}" if o["p2p"][0] > OSCILLATING else "—"
        lines.append(f"| {o['tau'] * 1000:g} | {o['dt'] * 1000:g} | `{o['leader']}` |"
                     f" {o['window'][0]:.4g}-{o['window'][1]:.4g} | {o['p2p'][0]:.2g} | {hz} |"
                     f" {max(o['p2p'][1:]):.2g} | {o['contacts']} |")

    def oscillates(o: Mapping[str, Any]) -> bool:
        return bool(max(o["p2p"]) > OSCILLATING)

    paper_1ms = [o for o in runs if o["leader"] == "paper" and o["dt"] == 0.001
                 and o["duration"] == 20.0]
    still = [f"{o['tau'] * 1000:g}" for o in paper_1ms if not oscillates(o)]
    moving = [o for o in paper_1ms if oscillates(o)]
    words = [f"At dt = 1 ms (the sweeps' step) the turn rates settle (every peak-to-peak"
             f" below {OSCILLATING:g} rad/s) at {', '.join(still) or 'none'} ms"]
    if moving:
        first = moving[0]
        words.append(
            f" and oscillate from {first['tau'] * 1000:g} ms: the leader's at"
            f" {first['hz']:.3g} Hz, {first['p2p'][0]:.2g} rad/s peak-to-peak, the followers'"
            f" at most {max(first['p2p'][1:]):.2g} rad/s")
    words.append(".")
    long = [o for o in runs if o["duration"] > 20.0]
    for o in long:
        words.append(f" Run for {o['duration']:g} s, {o['tau'] * 1000:g} ms gives"
                     f" {o['p2p'][0]:.2g} rad/s over {o['window'][0]:.4g}-{o['window'][1]:.4g} s"
                     " (the horizon does not decide it).")
    for o in runs:
        if o["leader"] != "paper":
            words.append(f" With the leader on `{o['leader']}` instead of the paper's leader"
                         f" law, {o['tau'] * 1000:g} ms "
                         + ("still oscillates" if oscillates(o) else
                            f"does not (largest peak-to-peak {max(o['p2p']):.2g} rad/s): the"
                            " oscillation is the paper's leader law's loop with the lag, which"
                            " the followers carry") + ".")
    fine = [o for o in runs if o["dt"] != 0.001]
    if fine:
        osc_fine = [f"{o['tau'] * 1000:g}" for o in fine if oscillates(o)]
        tried = ", ".join(f"{o['tau'] * 1000:g}" for o in fine)
        at = ("every level tried" if len(osc_fine) == len(fine) else
              ", ".join(osc_fine) + " of" if osc_fine else "none of")
        words.append(f" At dt = {fine[0]['dt'] * 1000:g} ms the leader oscillates at {at}"
                     f" ({tried} ms)"
                     + (": where it starts depends on the step, so \"about 30 ms\" holds for"
                        " dt = 1 ms only" if osc_fine else "") + ".")
    return [*lines, "", "".join(words), ""]


def _lag_lines(res: Mapping[str, Any], feature: Feature) -> list[str]:
    """The lag section's two starts side by side and the heading-shift control."""
    controls = res.get("controls")
    if not controls or "turn_lag_rest" not in controls:  # another axis's controls
        return []
    rest, shift = controls["turn_lag_rest"], controls["turn_lag_shift"]
    first = {row["level"]: row for row in res["table"]}
    by_rest = {row["level"]: row for row in rest["table"]}
    lines = ["### Where the lag starts (issue 21)", "",
             "The lag is integrated exactly, but where it starts matters: Case 1's formation"
             " is already turning at u(0) = 3.5 rad/s at t = 0. Started from rest"
             " (`actuation.turn_lag_start: rest`, the behaviour before issue 21), every"
             " agent's turn rate rises from 0, so each heading falls behind, towards tau u(0)"
             " (17.5 mrad at 5 ms), over the first steps (measured below: the followers'"
             " stay there): the start moves, and"
             " on the law's one-sided formation (docs/convergence.md) a shift of the"
             " headings decides which side a start is on. The table above starts the lag at"
             " each agent's first command (the default, an agent already in flight); the"
             f" same samples started from rest (`{rest['sweep']}`: the same design and seed,"
             " so sample i starts identically in both"
             + ("" if _runs(rest["table"]) == _runs(res["table"]) else
                "; it runs a balanced prefix of them") + "):",
             "",
             "| turn-rate lag tau (ms) | first command: rate | 95 % interval | from rest: rate |"
             " 95 % interval |", "| --- | --- | --- | --- | --- |"]
    for level in sorted(set(first) | set(by_rest), key=_level_key):
        a, b = first.get(level), by_rest.get(level)
        lines.append(f"| {_level(level, feature.scale)} |"
                     f" {_pct(a['rate']) if a else '—'} | {_interval(a['ci95']) if a else '—'} |"
                     f" {_pct(b['rate']) if b else '—'} | {_interval(b['ci95']) if b else '—'} |")
    lines += ["", "From rest in full:", "", *table_lines(rest["table"], Feature(
        "turn_lag_rest", "", "actuation.turn_lag", "turn-rate lag tau (ms), from rest",
        1000.0, {}, "")), "",
        "The control: no lag at all, every follower's heading shifted by -tau u(0) at the"
        f" start (`{shift['sweep']}`; the leader is not shifted):", "",
        *table_lines(shift["table"], Feature(
            "turn_lag_shift", "", "perturb_heading.offset", "heading shift, no lag (mrad)",
            1000.0, {}, "")), ""]
    shifted = {row["level"]: row for row in shift["table"]}
    moved, still = shifted.get(-0.0175), shifted.get(0.0)
    behind = res.get("behind")
    if behind:
        followers = behind["shift"][1:]
        kept = all(abs(d + p) < 0.2 * p for d, p in zip(followers, behind["predicted"][1:],
                                                          strict=True))
        leader_back = abs(behind["shift"][0]) < 0.2 * behind["predicted"][0]
        lines += [
            f"The start, measured (the unperturbed start, tau = {behind['tau'] * 1000:g} ms):"
            f" each agent's heading at t = {behind['t']:g} s from rest minus from the first"
            f" command is {', '.join(f'{d * 1000:+.3g}' for d in behind['shift'])} mrad"
            f" (agents {', '.join(map(str, behind['ids']))}), against -tau u(0) ="
            f" {', '.join(f'{-p * 1000:+.3g}' for p in behind['predicted'])} mrad."
            + (" The followers' headings stay about tau u(0) behind" if kept else
               " The followers' headings do not stay tau u(0) behind")
            + ("; the leader's own law brings its heading back (the heading-shift control"
               " shifts the followers only)." if leader_back else "."), ""]
    if moved and still and 0.005 in first and 0.005 in by_rest:
        r5, f5 = by_rest[0.005], first[0.005]
        # the control decides only what its intervals resolve
        above = moved["ci95"][0] > still["ci95"][1]
        alike = moved["ci95"][0] <= r5["ci95"][1] and r5["ci95"][0] <= moved["ci95"][1]
        verdict = (" The lag from rest \"helped\" by moving the start, not by lagging: the"
                   " shift alone moves the rate above the unshifted one's interval, to where"
                   " the lag from rest puts it." if above and alike else
                   " The control does not resolve it: the shifted rate's interval "
                   + ("does not lie above the unshifted one's" if not above else
                      "does not overlap the 5 ms lag from rest's") + ".")
        lines += [
            f"Read together: without any lag, the followers' headings shifted by -17.5 mrad"
            f" (tau u(0) at 5 ms) converge safely at {_pct(moved['rate'])}"
            f" {_interval(moved['ci95'])} against {_pct(still['rate'])}"
            f" {_interval(still['ci95'])} unshifted; a 5 ms lag from rest gives"
            f" {_pct(r5['rate'])} {_interval(r5['ci95'])}, started at the first command"
            f" {_pct(f5['rate'])} {_interval(f5['ci95'])}.{verdict} (The rates do not depend"
            " on the machine's load.)", ""]
    rate_errors = res.get("rate_errors")
    if rate_errors:
        worded = [f"{_level(level, feature.scale)} ms: {n} of {m}"
                  for level, (n, m) in sorted(rate_errors.items(), key=lambda kv: kv[0]) if m]
        if worded:
            lines += ["Of the runs judged `not_converged` at the first command, those whose"
                      " verdict line names a turn-rate error above the tolerance: "
                      + "; ".join(worded) + ".", ""]
    return [*lines, *_osc_lines(res.get("oscillation", []))]


def _runs(table: Sequence[Mapping[str, Any]]) -> int:
    """Samples in a table: its runs and the ones not run."""
    return sum(int(row["n"]) + int(row["not_run"]) for row in table)


def _section(f: Feature, res: Mapping[str, Any]) -> list[str]:
    note = [res["note"], ""] if res.get("note") else []
    if res.get("load"):  # the outcomes are seeded runs: the load changes only their time
        note += [f"Measured on: {res['load']} (the outcomes do not depend on it).", ""]
    return [f"## {f.title}", "", *note, *table_lines(res["table"], f), "",
            reading(res["table"], f), "", *_lag_lines(res, f), *_delay_lines(res, f),
            *_example_lines(f, res["example"])]


def _summary_row(f: Feature, res: Mapping[str, Any]) -> str:
    t = res["table"]
    return (f"| {f.title} | `{res['sweep']}` | {res['samples']} |"
            f" {_pct(t[0]['rate']) if t else '—'} |"
            f" {_pct(t[-1]['rate']) if t else '—'} |")


def splice(text: str, f: Feature, res: Mapping[str, Any]) -> str:
    """``text`` (docs/beyond.md) with feature ``f``'s summary row and section replaced by
    ``res`` (``--only``: the other axes keep what their last run measured); the text's
    final newline is kept."""
    lines = text.split("\n")
    head = f"| {f.title} | "
    lines = [_summary_row(f, res) if ln.startswith(head) else ln for ln in lines]
    start = lines.index(f"## {f.title}")
    end = next((k for k in range(start + 1, len(lines)) if lines[k].startswith("## ")),
               len(lines))
    return "\n".join(lines[:start] + _section(f, res) + lines[end:])


def build_report(results: Mapping[str, Mapping[str, Any]]) -> str:
    """docs/beyond.md from the measured ``results`` (per feature key: ``table``,
    ``samples``, ``sweep`` (its file), ``design`` (:func:`sweep_design`), ``example``)."""
    d = results[FEATURES[0].key]["design"]
    lines = [
        "# Past the paper's assumptions",
        "",
        "Generated by `python tools/beyond_report.py` (`--check` reruns it and fails if this"
        " file is stale); every number is measured by that run. The published laws"
        " (`law: paper`) with the ray-cast sensor, in `record` contact mode, on Case 1's"
        " admissible variant (`scenarios/paper/case1_admissible.yaml`), over each of issue"
        " 15's axes in turn, the others off. Each sample perturbs every follower's start"
        f" (Gaussian, {d['position_sd']:g} m in position and {d['heading_sd']:g} rad in"
        " heading) so that a rate is a rate over nearby starts, not one run repeated."
        f" *Converged safely*: no contact (agent or obstacle) in {d['duration']:g} s and the"
        " run's convergence judgement (docs/convergence.md) says `converging` over its last"
        f" {d['window']:g} s: every radius error (about the target where it is) within"
        f" {d['radius_tolerance']:g} m and every follower's turn-rate error within"
        f" {d['turn_rate_tolerance']:g} rad/s at every tail sample, none growing, |A| bounded"
        " away from 0 and V above the Euler step's boundary where that boundary applies"
        " (docs/convergence.md, \"Which evidence each verdict rests on\": with a moving"
        " target it is not used, with a sensing delay the delayed step's fixed points are"
        " used instead, with obstacles or a turn-rate lag it is an approximation). A run"
        " whose |A| came below"
        " `monitors.singular_A` is a *singular passage* and one whose trend or margin says it"
        " is leaving a *slow escape*; neither counts as success (docs/performance.md,"
        " outcomes). A run is stopped at its first contact. Rates are among the runs (`not"
        " run`: invalid or failed samples), with 95 % Wilson intervals.",
        "",
    ]
    lines += ["| axis | sweep | samples | first level | last level |",
              "| --- | --- | --- | --- | --- |"]
    for f in FEATURES:
        lines.append(_summary_row(f, results[f.key]))
    lines.append("")
    for f in FEATURES:
        lines += _section(f, results[f.key])
    return "\n".join(lines)


# ------------------------------------------------------------------ runs


def _base() -> dict[str, Any]:
    return yaml.safe_load(BASE.read_text())


def example_mapping(feature: Feature, duration: float | None = None) -> dict[str, Any]:
    """The base scenario with the feature's example changes (nested mappings merged)."""
    data = _base()
    for key, value in copy.deepcopy(dict(feature.example)).items():
        if isinstance(value, dict) and isinstance(data.get(key), dict):
            data[key] = {**data[key], **value}
        else:
            data[key] = value
    data["name"] = f"case1-admissible-{feature.key.replace('_', '-')}"
    if duration is not None:
        data["duration"] = duration
    return data


def _contact_kind(c: Any) -> str:
    return str(getattr(c, "kind", "agent"))


def probe(feature: Feature, simulate: Callable[[Any], Any],
          scenario_from_mapping: Callable[[Any], Any]) -> str | None:
    """Why the world does not implement ``feature`` (None: it does). One second with the
    feature against one second without: an obstacle must give an obstacle contact, the
    others must change the trajectory."""
    try:
        on = simulate(scenario_from_mapping(example_mapping(feature, 1.0)))
    except Exception as exc:  # noqa: BLE001 - a world that cannot run it does not have it
        return f"a run with {feature.example_words} fails: {type(exc).__name__}: {exc}"
    if feature.key == "obstacle":
        if not any(_contact_kind(c) == "obstacle" for c in on.contacts):
            return "an agent driven across a pillar logs no obstacle contact"
        return None
    off_data = _base()
    off_data["duration"] = 1.0
    off = simulate(scenario_from_mapping(off_data))
    if (on.x[-1] == off.x[-1]).all() and (on.y[-1] == off.y[-1]).all():
        return f"{feature.example_words} leaves the trajectory unchanged"
    return None


def _summary_numbers(summary: Mapping[str, Any], r: Any) -> dict[str, Any]:
    from circnav_phys.results.summary import verdict
    from circnav_phys.sweep.outcome import final_errors

    worst_r, worst_u = final_errors(summary)
    first = min(r.contacts, key=lambda c: c.start) if r.contacts else None
    who = None
    if first is not None:
        who = (f"agent {first.a} and obstacles[{first.b}]" if _contact_kind(first) ==
               "obstacle" else f"agents {first.a} and {first.b}")
    lost = [k for k, a in summary["agents"].items()
            if a["present_at_end"] and a["desired_radius"] is None]
    undefined = (f"undefined: agent{'s' if len(lost) > 1 else ''} {', '.join(lost)} end"
                 " without a desired radius (no path to a leader)" if lost else "undefined")
    return {"status": r.status, "contacts": len(r.contacts),
            "first_contact": None if first is None else {"start": first.start, "who": who},
            "radius_error": f"{worst_r:.3g} m" if math.isfinite(worst_r) else undefined,
            "sync_error": f"{worst_u:.3g} rad/s" if math.isfinite(worst_u) else "undefined",
            "verdict": verdict(r).text}


def run_example(feature: Feature, figures: bool) -> dict[str, Any]:
    from circnav_phys.figures.run import save_figures
    from circnav_phys.results.summary import summary_dict
    from circnav_phys.scenario.model import scenario_from_mapping
    from circnav_phys.sim.world import simulate

    s = scenario_from_mapping(example_mapping(feature))
    r = simulate(s)
    if figures:
        ranges = [a.sensor_range or s.sensor.range or math.inf for a in s.all_agents]
        failed = save_figures(r, FIGURES / feature.key, ranges=ranges, figures=EXAMPLE_FIGURES)
        if failed:
            raise RuntimeError(f"{feature.key}: figures not drawn: {failed}")
    return _summary_numbers(summary_dict(r, "beyond_report"), r)


def sweep_design(sweep: Any) -> dict[str, float]:
    """What the report's introduction states of a sweep: the perturbations, the run's
    length and the classification thresholds."""
    pert = sweep.perturbations
    return {"position_sd": pert["perturb_position"].sd, "heading_sd": pert["perturb_heading"].sd,
            "duration": float(sweep.base["duration"]),
            "radius_tolerance": sweep.spec.classify.radius_tolerance,
            "turn_rate_tolerance": sweep.spec.classify.turn_rate_tolerance,
            "window": sweep.spec.classify.window}


def _swept(sweep: Any, out: Path, **kw: Any) -> Any:
    """run_sweep into ``out``, with the machine's 1-minute load average when its samples
    ran kept beside them (``load.json``; a resumed sweep that runs nothing keeps the
    earlier one), for the report to say on what load it was measured."""
    import json
    import os

    from circnav_phys.sweep import run_sweep

    before = os.getloadavg()[0]
    run = run_sweep(sweep, out, **kw)
    if run.ran:
        (out / "load.json").write_text(json.dumps(
            {"ran": run.ran, "load_start": before, "load_end": os.getloadavg()[0]}))
    return run


def loads(out: Path, keys: Sequence[str]) -> str:
    """The load averages recorded for the sweeps ``keys`` under ``out``, in words."""
    import json

    seen = []
    for key in keys:
        path = out / key / "load.json"
        if path.exists():
            d = json.loads(path.read_text())
            seen.append(f"`{key}` {d['load_start']:.1f} at its start, {d['load_end']:.1f} at"
                        " its end" if "readings" not in d else  # read while it ran (uptime)
                        f"`{key}` {min(d['readings']):.1f} to {max(d['readings']):.1f}"
                        f" ({len(d['readings'])} readings while it ran)")
        else:
            seen.append(f"`{key}` not recorded")
    return ("the 1-minute load average of the shared 2-core machine during each sweep: "
            + ", ".join(seen))


def run_feature(feature: Feature, out: Path, workers: int | None, figures: bool,
                samples: int | None = None) -> dict[str, Any]:
    from circnav_phys.sweep import load_sweep

    path = SWEEPS / f"beyond_{feature.key}.yaml"
    sweep = load_sweep(path)
    run = _swept(sweep, out / feature.key, workers=workers, figures=figures,
                 samples=samples)
    if not run.complete:
        raise RuntimeError(f"{path.name}: {run.failure or 'interrupted'}")
    if figures:
        FIGURES.joinpath(feature.key).mkdir(parents=True, exist_ok=True)
        shutil.copyfile(out / feature.key / "basin.png", FIGURES / feature.key / "basin.png")
    ran = [r for r in run.rows if r["outcome"] in RUN_OUTCOMES]
    print(f"  {feature.key}: {len(run.rows)} samples, {len(ran)} runs", file=sys.stderr)
    controls: dict[str, Any] = {}
    extra: dict[str, Any] = {}  # the axis's own readings beside its table
    if feature.key == "turn_lag":
        from circnav_phys.scenario.model import scenario_from_mapping
        from circnav_phys.sim.world import simulate

        extra["rate_errors"] = {
            level: (sum("turn-rate error up to" in r["message"] for r in stuck), len(stuck))
            for level in sorted({r[f"param:{feature.param}"] for r in run.rows})
            if (stuck := [r for r in run.rows if r[f"param:{feature.param}"] == level
                          and r["outcome"] == "not_converged"])}
        extra["behind"] = heading_behind(simulate, scenario_from_mapping)
        extra["oscillation"] = lag_oscillation(simulate, scenario_from_mapping)
    if feature.key == "delay":
        extra["first_contacts"] = first_contacts(run.rows, feature.param)
        base = _base()
        (leader,) = [a for a in base["agents"] if a["role"] == "leader"]
        extra["start_up"] = {"delay": max(r[f"param:{feature.param}"] for r in run.rows),
                             "speed": max(a["speed"] for a in base["agents"]),
                             "omega": leader["speed"] / leader["radius"]}
    for key, param, _, _ in CONTROLS.get(feature.key, ()):
        c_path = SWEEPS / f"beyond_{key}.yaml"
        c_run = _swept(load_sweep(c_path), out / key, workers=workers, figures=False,
                       samples=samples if feature.key == "delay" else None)
        if not c_run.complete:
            raise RuntimeError(f"{c_path.name}: {c_run.failure or 'interrupted'}")
        controls[key] = {"table": axis_table(c_run.rows, param),
                         "first_contacts": first_contacts(c_run.rows, param),
                         "sweep": str(c_path.relative_to(ROOT))}
        print(f"  {key}: {len(c_run.rows)} samples", file=sys.stderr)
    swept = [feature.key, *(key for key, *_ in CONTROLS.get(feature.key, ())
                            if key in controls)]
    return {"table": axis_table(run.rows, feature.param), "samples": len(run.rows),
            "load": loads(out, swept),
            "sweep": str(path.relative_to(ROOT)), "design": sweep_design(sweep),
            "example": run_example(feature, figures), "controls": controls, **extra}


def run_all(workers: int | None, figures: bool, keep: Path | None,
            only: str | None = None, samples: int | None = None) -> dict[str, Any]:
    from circnav_phys.scenario.model import scenario_from_mapping
    from circnav_phys.sim.world import simulate

    features = [f for f in FEATURES if only is None or f.key == only]
    missing = [(f.key, why) for f in features
               if (why := probe(f, simulate, scenario_from_mapping)) is not None]
    if missing:
        raise SystemExit("the world does not implement issue 15 yet, so nothing would be"
                         " measured:\n" + "\n".join(f"  {k}: {why}" for k, why in missing))
    with tempfile.TemporaryDirectory(prefix="beyond-") as tmp:
        out = keep if keep is not None else Path(tmp)
        results = {f.key: run_feature(f, out, workers, figures, samples) for f in features}
    designs = {f.key: results[f.key]["design"] for f in features}
    if len({tuple(d.values()) for d in designs.values()}) != 1:
        raise SystemExit(f"the sweeps must share one design (the report states one): {designs}")
    return results


def _comparable(text: str) -> list[str]:
    """``text``'s lines without those that say when and how a section was measured
    (the machine's load, and an ``--only`` run's note without ``--samples``) and the
    blank line after each: a seeded axis rerun alone, or on another day, gives the same
    rows, so only these lines may differ from a full run's."""
    lines = text.splitlines()
    kept: list[str] = []
    skip = False
    for line in lines:
        if skip and line == "":
            skip = False
            continue
        skip = line.startswith("Measured on: ") or (
            line.startswith("This section alone was measured by `python tools/beyond_report.py"
                            " --only") and "--samples" not in line)
        if not skip:
            kept.append(line)
    return kept


def check(text: str, committed: Path = REPORT) -> list[str]:
    """The lines where ``committed`` differs from ``text`` (empty: up to date), leaving
    aside the lines that say when and how a section was measured (:func:`_comparable`)."""
    old = committed.read_text() if committed.exists() else None
    if old is not None and _comparable(old) == _comparable(text):
        return []
    return list(difflib.unified_diff(_comparable(old or ""), _comparable(text), "committed",
                                     "fresh", lineterm="", n=0)) or ["(no report yet)"]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--check", action="store_true",
                   help="fail if docs/beyond.md differs from a fresh run")
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--keep", type=Path, default=None,
                   help="keep the sweeps' outputs here (resumes what is there)")
    p.add_argument("--only", choices=[f.key for f in FEATURES], default=None,
                   help="rerun one axis and rewrite only its section and summary row")
    p.add_argument("--samples", type=int, default=None,
                   help="with --only: the first N samples of its sweep (a balanced prefix)")
    args = p.parse_args(argv)
    if args.check and args.keep is not None:
        p.error("--check runs every sample afresh: --keep would resume")
    if args.check and args.only is not None:
        p.error("--check compares the whole report: it reruns every axis")
    if args.samples is not None and args.only is None:
        p.error("--samples needs --only (the whole report runs every sample)")
    print(f"running {'the ' + args.only + ' axis' if args.only else str(len(FEATURES)) + ' sweeps'}"
          f" of {BASE.name}...", file=sys.stderr)
    results = run_all(args.workers, figures=not args.check, keep=args.keep, only=args.only,
                      samples=args.samples)
    if args.only is not None:
        feature = next(f for f in FEATURES if f.key == args.only)
        prefix = (f", the first {args.samples} samples of its sweep (a balanced prefix)"
                  if args.samples is not None else "")
        results[args.only]["note"] = (
            f"This section alone was measured by `python tools/beyond_report.py --only"
            f" {args.only}{' --samples ' + str(args.samples) if args.samples else ''}`"
            f"{prefix}; the other sections are from the last full run.")
        REPORT.write_text(splice(REPORT.read_text(), feature, results[args.only]))
        print(f"rewrote the {feature.title!r} section of {REPORT.relative_to(ROOT)}",
              file=sys.stderr)
        return 0
    text = build_report(results)
    if args.check:
        diff = check(text)
        if diff:
            print("docs/beyond.md is stale:\n" + "\n".join(diff[:60]), file=sys.stderr)
            return 1
        print("docs/beyond.md is up to date", file=sys.stderr)
        return 0
    REPORT.write_text(text)
    print(f"wrote {REPORT.relative_to(ROOT)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
