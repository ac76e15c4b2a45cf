"""A curated mutation check: small deliberate bugs the test suite must catch.

Each entry below is one bug in today's code (a sign flip, a threshold, an off-by-one in a
refinement depth, a dropped term, a broken write, ...) with the tests that should catch
it. Every mutant is applied, one at a time, to a temporary copy of the repository, the
listed tests are run there (``pytest -x``), and the mutant is *killed* if they fail. The
script prints the mutation score and every survivor, and exits 1 if any mutant survives
that is not marked harmless (with its reason), or if an entry no longer matches the code
(a stale entry: the code moved; update the entry with it).

    python tools/mutants.py              # all mutants, two at a time
    python tools/mutants.py --list       # the catalogue
    python tools/mutants.py --only NAME  # some of them (repeatable)

Before the mutants, the union of all listed tests runs once on the unmutated copy: a
mutant only counts as killed if its tests passed without it.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: Per-mutant time limit (s): a mutant that hangs its tests counts as killed, and says so.
TIMEOUT = 900


@dataclass(frozen=True)
class Mutant:
    name: str
    file: str
    """Path relative to the repository root."""
    original: str
    """Exact text to replace; it must occur exactly once in the file."""
    mutated: str
    tests: tuple[str, ...]
    """pytest node ids or files that must fail with the mutant in place."""
    why: str
    """The bug, in words."""
    harmless: str = ""
    """If not empty, the mutant is expected to survive, for this reason."""


_ATOMIC = ("    while True:\n"
           '        tmp = path.parent / f".{path.name}.{secrets.token_hex(6)}.tmp"\n')

MUTANTS: tuple[Mutant, ...] = (
    # ---- the readable laws (leader.py, follower.py): the reference the kernels follow
    Mutant("leader_saturates_at_v", "circnav_phys/laws/leader.py",
           "    saturated = abs(w) >= w_limit\n", "    saturated = abs(w) >= speed\n",
           ("tests/laws/test_leader_saturation.py", "tests/sim/test_kernels.py"),
           "the leader saturates at |w| >= v instead of w_limit * v"),
    Mutant("w_limit_default_0_9", "circnav_phys/laws/gains.py",
           "w_limit: Annotated[float, Field(gt=0, lt=1)] = 0.99",
           "w_limit: Annotated[float, Field(gt=0, lt=1)] = 0.9",
           ("tests/laws/test_leader_saturation.py",),
           "the scenario default w_limit is 0.9 instead of the documented 0.99"),
    Mutant("leader_feedforward_sign", "circnav_phys/laws/leader.py",
           "phi_star_dot = -sigma * w_prime * speed * math.cos(phi) / s",
           "phi_star_dot = sigma * w_prime * speed * math.cos(phi) / s",
           ("tests/laws/test_leader.py", "tests/sim/test_kernels.py"),
           "the sign of the leader's feed-forward phi*' is flipped"),
    Mutant("leader_radius_rule_off_by_one", "circnav_phys/laws/leader.py",
           "        radius += a * index\n", "        radius += a * (index - 1)\n",
           ("tests/laws/test_leader.py", "tests/sim/test_laws_world.py"),
           "Proposition 1's offset a*i uses i - 1"),
    Mutant("follower_barrier_sign", "circnav_phys/laws/follower.py",
           "_div(2.0 * mu * z2, eta * eta - z2 * z2)",
           "_div(2.0 * mu * z2, eta * eta + z2 * z2)",
           ("tests/laws/test_follower.py", "tests/sim/test_kernels.py"),
           "the barrier term of D has eta^2 + z2^2 in its denominator"),
    Mutant("follower_drops_neighbour_rate", "circnav_phys/laws/follower.py",
           "u = _div(c + z1 * gamma_j_dot + kappa", "u = _div(c + kappa",
           ("tests/laws/test_follower.py", "tests/sim/test_kernels.py"),
           "the follower law drops the z1 gamma_j' term"),
    Mutant("admissible_set_oplus", "circnav_phys/laws/follower.py",
           "return abs(a - a_star) <= abs(a_star) / oplus",
           "return abs(a - a_star) <= abs(a_star) * oplus",
           ("tests/laws/test_follower.py", "tests/analysis/test_checks.py"),
           "script-A_i uses |A*| * oplus instead of |A*| / oplus"),
    # ---- the compiled laws the world runs (_kernels/laws.py)
    Mutant("kernel_saturates_at_v", "circnav_phys/sim/_kernels/laws.py",
           "    saturated = abs(w) >= w_limit\n", "    saturated = abs(w) >= speed\n",
           ("tests/laws/test_leader_saturation.py", "tests/sim/test_kernels.py"),
           "the compiled leader law saturates at |w| >= v"),
    Mutant("kernel_feedforward_sign", "circnav_phys/sim/_kernels/laws.py",
           "phi_star_dot = -sigma * w_prime * speed * math.cos(phi) / s",
           "phi_star_dot = sigma * w_prime * speed * math.cos(phi) / s",
           ("tests/sim/test_reference_ode.py", "tests/sim/test_kernels.py"),
           "the compiled leader law's feed-forward has the wrong sign"),
    Mutant("kernel_barrier_sign", "circnav_phys/sim/_kernels/laws.py",
           "_div(2.0 * mu * z2, eta * eta - z2 * z2)",
           "_div(2.0 * mu * z2, eta * eta + z2 * z2)",
           ("tests/sim/test_reference_ode.py", "tests/sim/test_kernels.py"),
           "the compiled follower law's barrier term has eta^2 + z2^2"),
    Mutant("kernel_drops_neighbour_rate", "circnav_phys/sim/_kernels/laws.py",
           "u = _div(c + z1 * gamma_j_dot + kappa", "u = _div(c + kappa",
           ("tests/sim/test_reference_ode.py", "tests/sim/test_kernels.py"),
           "the compiled follower law drops the z1 gamma_j' term"),
    Mutant("singular_monitor_threshold", "circnav_phys/sim/_kernels/laws.py",
           "a_abs < thr, t, a_abs", "a_abs < 0.1 * thr, t, a_abs",
           ("tests/sim/test_laws_world.py",),
           "the singular_A monitor fires an order of magnitude late"),
    # ---- the ray-cast sensor: raycast.py (reference) and its compiled twin
    Mutant("raycast_one_level_less", "circnav_phys/sim/raycast.py",
           "    fracs = 0.5 ** np.arange(1, refine_depth + 1)\n",
           "    fracs = 0.5 ** np.arange(0, refine_depth)\n",
           ("tests/sim/test_raycast.py",),
           "the bisection's first level moves a whole bracket: one level less precise, the"
           " same ray count"),
    Mutant("raycast_edge_at_bracket_end", "circnav_phys/sim/raycast.py",
           "    edge = inn + 0.5 * last_step\n", "    edge = inn + last_step\n",
           ("tests/sim/test_raycast.py",),
           "each edge is reported at the end of its final bracket, not its middle"),
    Mutant("kernel_one_level_less", "circnav_phys/sim/_kernels/rays.py",
           "        fracs[level] = 0.5 ** (level + 1)\n",
           "        fracs[level] = 0.5 ** level\n",
           ("tests/sim/test_kernels.py", "tests/sim/test_raycast.py"),
           "the compiled sensor's bisection is one level less precise"),
    Mutant("kernel_edge_at_bracket_end", "circnav_phys/sim/_kernels/rays.py",
           "return (inn0 + total) + 0.5 * last_step, inn0 + total, blind, moved, True",
           "return (inn0 + total) + last_step, inn0 + total, blind, moved, True",
           ("tests/sim/test_kernels.py", "tests/sim/test_raycast.py"),
           "the compiled sensor reports an isolated disk's edge at its bracket's end"),
    Mutant("kernel_ignores_range_clip", "circnav_phys/sim/_kernels/rays.py",
           "    if tangent <= max_range * (1.0 - 1e-12):\n", "    if True:\n",
           ("tests/sim/test_kernels.py", "tests/sim/test_raycast.py"),
           "the fast path takes a disk the range circle cuts as whole; its certifying rays"
           " catch it and the disk falls back to the general path (same reading, more rays)"),
    Mutant("kernel_rays_pass_through_obstacles", "circnav_phys/sim/_kernels/rays.py",
           "    if hit and n_ob > 0:\n", "    if False:\n",
           ("tests/sim/test_obstacle_sensing.py",),
           "the compiled sensor's rays are not stopped by obstacles (a disk behind a wall"
           " is seen whole)"),
    # ---- the convergence judgement and the sweep's outcomes
    Mutant("margin_against_zero", "circnav_phys/analysis/convergence.py",
           "    if math.isfinite(boundary) and margin < boundary:\n",
           "    if math.isfinite(boundary) and margin < 0.0:\n",
           ("tests/analysis/test_convergence.py",),
           "V - V(eq) is judged against 0 instead of the Euler step's own boundary"),
    Mutant("singular_passage_counted_as_success", "circnav_phys/sweep/outcome.py",
           '"singular_passage": "singular_passage"', '"singular_passage": "converging"',
           ("tests/analysis/test_convergence.py", "tests/sweep/test_sweep.py",
            "tests/sweep/test_sweep_signals.py"),
           "a run whose |A| passed below the threshold counts as converging"),
    # ---- graph, sensing schedule, noise
    Mutant("ties_to_highest_id", "circnav_phys/sim/topology.py",
           "key=lambda c: (-c[1], c[0]))[0]", "key=lambda c: (-c[1], -c[0]))[0]",
           ("tests/sim/test_topology.py",),
           "equal subtended angles go to the highest id instead of the lowest"),
    Mutant("kernel_ties_to_highest_id", "circnav_phys/sim/_kernels/graph.py",
           "id_rank[s_col[q]] < id_rank[s_col[best]]",
           "id_rank[s_col[q]] > id_rank[s_col[best]]",
           ("tests/sim/test_topology.py",),
           "in the world, equal subtended angles go to the highest id"),
    Mutant("kernel_cycle_called_no_neighbour", "circnav_phys/sim/_kernels/graph.py",
           "                reason[chain[m]] = NP_CYCLE\n",
           "                reason[chain[m]] = NP_NO_NEIGHBOUR\n",
           ("tests/sim/test_topology.py", "tests/sim/test_kernels.py"),
           "followers in a cycle are reported as sensing nobody"),
    Mutant("kernel_static_never_repicks", "circnav_phys/sim/_kernels/graph.py",
           "                j = pick  # its neighbour has left the run: pick once more\n",
           "                j = -1\n",
           ("tests/sim/test_events.py",),
           "a static follower whose neighbour leaves follows nobody for the rest of the run"),
    Mutant("kernel_rate_estimate_halved", "circnav_phys/sim/_kernels/graph.py",
           "rate = wrap(gamma[j] - prev[c, 2]) / (t - prev[c, 1])",
           "rate = wrap(gamma[j] - prev[c, 2]) / (2.0 * (t - prev[c, 1]))",
           ("tests/sim/test_sensor_world.py",),
           "the estimated neighbour turn rate is half the heading difference rate"),
    Mutant("sample_and_hold_ignored", "circnav_phys/sim/world.py",
           "        self._next_sense = self.t + self.scenario.sensor.period\n",
           "        self._next_sense = self.t\n",
           ("tests/sim/test_sensor_world.py",),
           "sensor.period is ignored: every step is a sensing sample"),
    # in-process tests first: test_determinism's three `circnav run` children each start
    # an interpreter, and in a mutant's cold copy the first compiles the kernels in it
    # (minutes; 879 s of the 900 s limit in CI); these fail at their first comparison
    Mutant("noise_unseeded", "circnav_phys/sim/world.py",
           "self.rng = np.random.default_rng(s.seed)", "self.rng = np.random.default_rng()",
           ("tests/sim/test_beyond_world.py::"
            "test_the_world_moves_each_noisy_agent_by_noisy_speed_clipped_at_standstill",
            "tests/sim/test_sensor_world.py::"
            "test_same_seed_with_noise_gives_identical_runs_and_another_seed_does_not"),
           "sensor and speed noise are drawn from an unseeded generator"),
    # ---- integration and recording
    Mutant("euler_half_turn", "circnav_phys/sim/_kernels/motion.py",
           "            gamma[c] = wrap(gamma[c] + u[c] * dt)\n",
           "            gamma[c] = wrap(gamma[c] + u[c] * dt * 0.5)\n",
           ("tests/sim/test_contacts.py", "tests/sim/test_reference_ode.py"),
           "the heading advances by u dt / 2 per step"),
    Mutant("recorder_u_off_by_one", "circnav_phys/sim/_kernels/motion.py",
           "            uu[i - 1, c] = u[c] if math.isfinite(x[i - 1, c]) else math.nan\n",
           "            pass\n",
           ("tests/sim/test_contacts.py",),
           "u[k] is not the command applied over [t_k, t_k+1)"),
    # ---- contacts
    Mutant("contact_reach_ignores_step", "circnav_phys/sim/_kernels/contacts.py",
           "    reach = limit + 2.0 * longest\n", "    reach = limit\n",
           ("tests/sim/test_contacts_many.py", "tests/sim/test_kernels.py"),
           "above 48 agents the candidate search ignores the step length"),
    Mutant("swept_limit_not_squared", "circnav_phys/sim/_kernels/contacts.py",
           "            c = (d0x * d0x + d0y * d0y) - limit * limit\n",
           "            c = (d0x * d0x + d0y * d0y) - limit\n",
           ("tests/sim/test_contacts.py",),
           "the swept check's crossing times use 2 R_s instead of (2 R_s)^2"),
    Mutant("contact_never_closes", "circnav_phys/sim/contacts.py",
           "                self._close((a, b), t0 + s_out * dt)\n",
           "                touching.add((a, b))\n",
           ("tests/sim/test_contacts.py", "tests/sim/test_contacts_many.py"),
           "a contact episode is not closed at the exact exit time"),
    # ---- results and sweeps
    Mutant("atomic_write_direct", "circnav_phys/results/outdir.py",
           _ATOMIC, "    path.write_bytes(data)\n    return\n" + _ATOMIC,
           ("tests/results/test_atomic_write.py",),
           "atomic_write writes the file in place"),
    Mutant("rates_over_all_rows", "circnav_phys/sweep/stats.py",
           '    ran = [r for r in rows if r["outcome"] in RUN_OUTCOMES]\n',
           "    ran = list(rows)\n",
           ("tests/sweep/test_sweep_rates.py",),
           "sweep success rates are divided by every row, invalid and error included"),
    Mutant("wilson_90_percent", "circnav_phys/sweep/stats.py",
           "_Z95 = 1.959963984540054", "_Z95 = 1.6448536269514722",
           ("tests/sweep/test_sweep_rates.py", "tests/sweep/test_sweep.py"),
           "Wilson intervals at 90 % instead of 95 %"),
    # ---- issue 26: the arithmetic's edges, hostile laws, exhaustion, the first hour
    Mutant("no_smallest_length", "circnav_phys/scenario/rules.py",
           "    if radius is not None and radius < MIN_LENGTH:\n",
           "    if radius is not None and radius < 0.0:\n",
           ("tests/sim/test_extremes.py::test_a_safety_radius_too_small_for_the_contact_tests_is_refused",),
           "a safety radius whose squared terms underflow in the swept tests is accepted"),
    Mutant("pymunk_alone_opens_an_obstacle_episode", "circnav_phys/sim/contacts.py",
           "        for key in [k for k in self._open_ob if k not in touching]:\n",
           "        for key in seen - touching:\n"
           "            touching.add(key)\n"
           "            self._open_ob.setdefault(key, _Open(t0 + dt)).pymunk = True\n"
           "        for key in [k for k in self._open_ob if k not in touching]:\n",
           ("tests/sim/test_extremes.py::test_a_polygon_edge_exactly_touching_the_path_is_no_contact",),
           "pymunk's touch of a polygon edge at exactly R_s is logged as a contact"),
    Mutant("lag_underflow_jumps_to_the_command", "circnav_phys/scenario/actuation.py",
           "mean = gain / x if x > 0.0 else 1.0", "mean = gain / x if x > 0.0 else 0.0",
           ("tests/sim/test_extremes.py::test_a_lag_so_slow_that_dt_over_tau_underflows_holds_the_rate",),
           "a lag whose dt/tau underflows applies the command at once"),
    Mutant("tail_sized_by_tail_not_run", "circnav_phys/sim/arrays.py",
           "                             s.n_steps // self._tail_stride + 1)) + 1",
           "                             math.inf)) + 1",
           ("tests/sim/test_extremes.py::"
            "test_a_tail_longer_than_the_run_keeps_the_whole_run_in_a_ring_of_its_size",),
           "the tail ring is sized by recording.tail however short the run"),
    Mutant("law_system_exit_escapes", "circnav_phys/sim/commands.py",
           "        except BaseException as exc:  # noqa: BLE001 - a user's law: its failure,",
           "        except Exception as exc:  # noqa: BLE001 - a user's law: its failure,",
           ("tests/laws/test_hostile_laws.py::test_whatever_a_law_raises_or_returns_the_run_ends_with_status_error",),
           "a law's SystemExit or GeneratorExit ends the process, not the run"),
    Mutant("law_keyboard_interrupt_always_ctrl_c", "circnav_phys/sim/commands.py",
           "            if _signal_may_raise():  # it may be Ctrl-C itself",
           "            if True:  # it may be Ctrl-C itself",
           ("tests/laws/test_hostile_laws.py::"
            "test_a_keyboard_interrupt_from_a_law_is_the_laws_error_where_no_signal_raises_one",),
           "a law's own KeyboardInterrupt is reported as Ctrl-C"),
    Mutant("out_not_resolved", "circnav_phys/results/outdir.py",
           "    return OutputDir(Path(os.path.abspath(out)), lock_fd,"
           " Path(os.path.abspath(staging)))",
           "    return OutputDir(out, lock_fd, staging)",
           ("tests/laws/test_hostile_laws.py::test_a_law_that_changes_directory_does_not_move_the_results",),
           "a law's os.chdir moves the results away from the claimed --out"),
    Mutant("law_import_system_exit_escapes", "circnav_phys/laws/registry.py",
           "    except BaseException as exc:  # noqa: BLE001 - a user's module: any failure,",
           "    except Exception as exc:  # noqa: BLE001 - a user's module: any failure,",
           ("tests/laws/test_hostile_laws.py::test_a_law_module_that_exits_or_fails_oddly_at_import_is_a_scenario_error",),
           "a law module's SystemExit at import silences circnav run and check"),
    Mutant("law_time_limit_bool", "circnav_phys/laws/interface.py",
           "        if isinstance(self.time_limit, bool) or not (",
           "        if not (",
           ("tests/laws/test_hostile_laws.py::test_a_laws_time_limit_must_be_a_number_not_a_bool",),
           "Law(time_limit=True) is accepted as one second"),
    Mutant("cells_unbounded", "circnav_phys/sweep/load.py",
           "    if cells > MAX_CELLS:\n", "    if cells > 100 * MAX_CELLS:\n",
           ("tests/sweep/test_sweep_errors.py::test_more_cells_than_the_limit_is_an_error_before_anything_runs",),
           "a sweep of 10,201 cells is accepted"),
    Mutant("batch_ignores_stop_on_contact", "circnav_phys/sim/batch.py",
           "    if stop_on_contact and w.contacts.count:\n",
           "    if False:\n",
           ("tests/sim/test_batch_world.py::"
            "test_a_run_touching_early_leaves_while_the_others_go_on",),
           "a batched run goes on past its first contact where alone it stops"),
    Mutant("batch_shares_one_sensing", "circnav_phys/sim/_kernels/batch.py",
           "        n_s[m] = sense_raycast_phase(states[idx[m]])\n",
           "        n_s[m] = sense_raycast_phase(states[idx[0]])\n",
           ("tests/sim/test_batch_world.py::"
            "test_a_batch_of_every_feature_gives_each_run_as_alone",),
           "every run of a ray-cast batch gets the first run's sightings"),
    Mutant("workers_not_capped_by_memory", "circnav_phys/sweep/exec.py",
           "    capped = max(1, min(n, todo, held))\n", "    capped = max(1, min(n, todo))\n",
           ("tests/sweep/test_sweep_errors.py::test_workers_are_capped_at_the_samples_and_the_memory",),
           "--workers is not capped at what the memory holds"),
    Mutant("lock_kept_by_forked_children", "circnav_phys/results/outdir.py",
           "    _HELD.add(fd)\n", "",
           ("tests/sweep/test_sweep_errors.py::test_an_orphaned_worker_does_not_hold_the_out_lock",),
           "a forked worker keeps the --out lock after its parent released it"),
    Mutant("duplicate_index_last_wins", "circnav_phys/sweep/store.py",
           "                if index in lines:\n", "                if False:\n",
           ("tests/sweep/test_sweep_errors.py::test_a_duplicated_index_in_the_resume_log_is_refused",),
           "two lines of one sample in samples.jsonl: the last wins silently"),
    Mutant("yaml_pure_python_only", "circnav_phys/validation.py",
           "    if _FastLoader is not None:\n", "    if False:\n",
           ("tests/scenario/test_bad_files.py::"
            "test_files_are_read_with_libyaml_where_pyyaml_has_it_and_read_the_same",),
           "files are parsed by the pure-Python YAML parser although libyaml is there"),
    Mutant("summary_drops_other_kinds", "circnav_phys/results/summary.py",
           "    for kind in kinds + optional + others:\n", "    for kind in kinds + optional:\n",
           ("tests/results/test_summary_kinds.py",),
           "summary.json leaves out neighbour_unseen (and any kind not listed)"),
    Mutant("sweep_file_read_as_a_scenario", "circnav_phys/scenario/model.py",
           'and "base" in data and "agents" not in data:', 'and "base" in data and False:',
           ("tests/scenario/test_bad_files.py::"
            "test_a_sweep_file_given_to_run_and_a_scenario_given_to_sweep_say_which_command",),
           "a sweep file given to circnav run gives a dozen 'unknown key' lines"),
    Mutant("law_file_relative_to_cwd", "circnav_phys/scenario/model.py",
           "_laws_beside(data, p.parent)", "_laws_beside(data, Path.cwd())",
           ("tests/laws/test_law_files.py::test_a_law_beside_its_scenario_runs_from_any_working_directory",),
           "a law file named beside its scenario is looked for in the working directory"),
    Mutant("distance_rounded_across_2rs", "circnav_phys/cli/common.py",
           "    return text if (float(text) < limit) == (d < limit) else repr(float(d))\n",
           "    return text\n",
           ("tests/cli/test_cli.py::test_a_distance_is_never_rounded_across_the_contact_distance",),
           "5.9999 m beside 2 R_s = 6 m is printed as 6 m"),
    Mutant("animate_verdict_not_first", "circnav_phys/cli/run.py",
           '        _emit(f"{verdict(result).text} (drawing the animation now; the report',
           '        _emit(f"(drawing the animation now; the report',
           ("tests/cli/test_cli.py::test_animate_says_the_verdict_before_drawing_and_names_a_missing_ffmpeg",),
           "--animate draws for a minute before saying the verdict"),
    Mutant("delay_fraction_silently_zero", "circnav_phys/scenario/delays.py",
           "        if n == 0 and abs(steps) <= tolerance:", "        if False:",
           ("tests/api/test_api_corners.py::test_a_delay_below_half_a_step_is_refused_not_silently_zero",),
           "sensor.delay: 1e-12 is silently no delay"),
    Mutant("torn_summary_called_another_scenario", "circnav_phys/results/outdir.py",
           "    if previous is None:  # torn by a kill", "    if False:  # torn by a kill",
           ("tests/api/test_api_corners.py::test_a_torn_summary_of_the_same_scenario_is_not_called_another_scenarios",),
           "a torn summary.json of the same scenario is called another scenario's"),
    Mutant("summary_not_committed_last", "circnav_phys/results/outdir.py",
           'key=lambda n: (n == "summary.json", n))', "key=lambda n: n)",
           ("tests/results/test_atomic_write.py::"
            "test_a_commit_moves_summary_json_last_and_lists_every_file_first",
            "tests/cli/test_interrupt.py::"
            "test_a_run_killed_between_the_renames_of_a_commit_keeps_a_readable_set"),
           "summary.json, the mark of a whole result set, is renamed in before the data"),
    Mutant("margin_without_the_boundary", "circnav_phys/sweep/outcome.py",
           'a["margin"] - a["boundary"] for a in followers', 'a["margin"] for a in followers',
           ("tests/sweep/test_sweep_structure.py::"
            "test_the_rows_margin_and_A_columns_are_the_least_over_the_followers",),
           "the row's margin column leaves out the Euler step's boundary"),
    Mutant("A_star_signed", "circnav_phys/sweep/outcome.py",
           'a["min_abs_A"] / abs(a["A_star"])', 'a["min_abs_A"] / a["A_star"]',
           ("tests/sweep/test_sweep_structure.py::"
            "test_the_rows_margin_and_A_columns_are_the_least_over_the_followers",),
           "a clockwise follower's min |A| / A* is negative in the row"),
    Mutant("obstacle_name_over_contacts", "circnav_phys/figures/marks.py",
           'style="italic", parse_math=False, zorder=0.6)', 'style="italic", parse_math=False)',
           ("tests/figures/test_beyond_render.py::"
            "test_an_obstacles_name_lies_under_the_contact_marks",),
           "an obstacle's name is drawn over the contact marks"),
    # ---- issue 26 item 14 and issue 22 (drawing): keys that fit, pairs' own colours, a
    # view that follows the agents, the filter's activity recorded and drawn
    Mutant("overview_key_five_columns", "circnav_phys/figures/run.py",
           "    key.below(fig, ncol=5, fontsize=8)",
           '    key.on(fig, loc="outside lower center", ncol=5, fontsize=8)',
           ("tests/figures/test_figure_layout.py::test_every_key_lies_inside_its_figure",),
           "the overview's key keeps five columns and is cut off at both edges"),
    Mutant("desired_radius_twice", "circnav_phys/figures/run.py",
           '        key.line(mk.DESIRED_KEY, color="0.3", ls=":", lw=0.9)',
           '        key.line("desired radius (dotted line)", color="0.3", ls=":", lw=0.9)',
           ("tests/figures/test_figure_layout.py::test_the_desired_radius_has_one_entry",),
           "panels (a) and (b) key the desired radius in two wordings"),
    Mutant("obstacle_name_on_obstacle", "circnav_phys/figures/marks.py",
           "    return float((lo[0] + hi[0]) / 2), float(hi[1])",
           "    return float((lo[0] + hi[0]) / 2), float((lo[1] + hi[1]) / 2)",
           ("tests/figures/test_figure_layout.py::test_an_obstacles_name_keeps_off_its_contact_marks",),
           "an obstacle's name sits on the obstacle, over its contact marks"),
    Mutant("pair_colours_are_agents", "circnav_phys/figures/run.py",
           "colours, styles = mk.PAIR_COLOURS, mk.PAIR_STYLES",
           "colours, styles = mk.AGENT_COLOURS, mk.PAIR_STYLES",
           ("tests/figures/test_figure_layout.py::test_pairs_have_colours_of_their_own",),
           "panel (d)'s pairs take the agents' colours"),
    Mutant("animation_view_fixed", "circnav_phys/figures/animation.py",
           "    w = max(1, round(VIEW_WINDOW * n))", "    w = n",
           ("tests/figures/test_figure_layout.py::test_the_animations_view_follows_the_agents",),
           "the animation's view is the whole run's extent in every frame"),
    Mutant("filter_activity_undrawn", "circnav_phys/figures/marks.py",
           "    mark_filter_active(r, ax, key)\n", "",
           ("tests/figures/test_figure_layout.py::test_the_filters_activity_is_drawn_with_a_key_only_when_it_acted",),
           "the time panels do not show where the filter changed a command"),
    Mutant("filter_activity_counts_steps", "circnav_phys/sim/recorder.py",
           "self._filter_acc[:, ksafety.A_ACTIVE].sum()",
           "self._filter_acc[:, ksafety.A_STEPS].sum()",
           ("tests/sim/test_filter_activity.py",),
           "the recorded activity counts filtered steps, not the ones the filter changed"),
    Mutant("filter_activity_not_written", "circnav_phys/results/summary.py",
           '        arrays["filter_active"] = r.filter_active', "        pass",
           ("tests/results/test_filter_activity_files.py",),
           "trajectory.npz leaves out the filter's activity"),
    Mutant("save_full_disk_raises", "circnav_phys/results/result.py",
           "            except OSError as exc:  # a full disk while drawing",
           "            except ValueError as exc:  # a full disk while drawing",
           ("tests/api/test_api_corners.py::test_save_on_a_full_disk_while_drawing_keeps_the_data_and_warns",),
           "Result.save raises OSError after committing the data when the figures fail"),
    # ---- issue 26's test net, round two: the code around the tested closed forms
    Mutant("turning_neighbour_without_its_speed", "circnav_phys/sim/_kernels/safety.py",
           "wj = vj * wj_rate if cfg[c, C_TURNING] > 0.0 else 0.0",
           "wj = wj_rate if cfg[c, C_TURNING] > 0.0 else 0.0",
           ("tests/sim/test_safety_inputs.py::"
            "test_a_turning_neighbours_acceleration_is_its_speed_times_its_turn_rate_normal",),
           "neighbour_motion turning takes the neighbour's acceleration as w_j n_j, not"
           " v_j w_j n_j"),
    Mutant("estimated_rate_read_as_the_body_rate", "circnav_phys/sim/_kernels/step.py",
           "st.s_nbr[q, N_RATE] = st.u[j] if flags[F_RATE_BODY] == 1 else 0.0",
           "st.s_nbr[q, N_RATE] = st.u[j]",
           ("tests/sim/test_safety_inputs.py::"
            "test_with_estimated_neighbour_rates_the_turning_assumption_is_the_straight_one",),
           "with neighbour_rate estimate the turning filter reads the neighbour's body rate,"
           " which the sensor does not give"),
    Mutant("uncertified_names_the_farthest", "circnav_phys/sim/_kernels/safety.py",
           "if inside and (worst_m < 0 or rng < nb[worst_m, 1]):",
           "if inside and (worst_m < 0 or rng > nb[worst_m, 1]):",
           ("tests/sim/test_safety_inputs.py::"
            "test_filter_uncertified_names_the_nearest_sighting_inside_the_barrier",),
           "filter_uncertified names the farthest sighting inside r, not the nearest"),
    Mutant("infeasible_names_another_agents_sighting", "circnav_phys/sim/_kernels/safety.py",
           "nb[c0, 0] if c0 >= 0 else c0,", "c0 if c0 >= 0 else c0,",
           ("tests/sim/test_safety_inputs.py::"
            "test_filter_infeasible_names_the_constraints_the_readable_solution_has_in_conflict",),
           "filter_infeasible names a conflict by its constraint's index, not its column"),
    Mutant("speed_noise_clip_reverses", "circnav_phys/scenario/actuation.py",
           "np.maximum(v * (1.0 + sd * z), 0.0)", "np.abs(v * (1.0 + sd * z))",
           ("tests/sim/test_beyond_world.py::"
            "test_the_world_moves_each_noisy_agent_by_noisy_speed_clipped_at_standstill",
            "tests/sim/test_beyond_motion.py"),
           "a speed draw below 0 moves the disk at |v (1 + sd z)| instead of standing still"),
    Mutant("speed_noise_one_draw_for_all", "circnav_phys/sim/world.py",
           "z = self._act_rng.standard_normal(live.size)", "z = self._act_rng.standard_normal()",
           ("tests/sim/test_beyond_world.py::"
            "test_the_world_moves_each_noisy_agent_by_noisy_speed_clipped_at_standstill",),
           "every noisy agent's speed takes the same draw in a step"),
    Mutant("rate_not_arrived_taken_as_zero", "circnav_phys/sim/_kernels/delays.py",
           "            use_j[c] = -1  # the neighbour's rate has not arrived yet: no reading\n"
           "            use_e2[c] = math.nan\n",
           "            use_held[c, H_RATE] = 0.0\n",
           ("tests/sim/test_beyond_world.py::"
            "test_a_communication_delay_delays_the_neighbours_turn_rate_alone",),
           "before the communicated rate arrives the follower uses the geometry with a rate"
           " of 0 instead of having no reading"),
    Mutant("zero_communication_delay_a_sample_late", "circnav_phys/sim/_kernels/delays.py",
           "    if comm == 0 and sampled:\n        return True\n",
           "    if False:\n        return True\n",
           ("tests/sim/test_beyond_world.py::"
            "test_a_communication_delay_delays_the_neighbours_turn_rate_alone",),
           "communication_delay 0 beside a sensor delay reads the rate of the previous sample"),
    Mutant("clockwise_judged_as_anticlockwise", "circnav_phys/analysis/convergence.py",
           "    sigma = _sigma(c, aid)\n", "    sigma = 1\n",
           ("tests/analysis/test_convergence.py::"
            "test_a_clockwise_formation_is_judged_as_the_mirror_image_of_its_anticlockwise_one",),
           "the judgement derives a clockwise follower's e2bar, A* and boundary as"
           " anticlockwise"),
    Mutant("moving_target_judged_about_its_start", "circnav_phys/analysis/convergence.py",
           '    if "tx" in r.tail:  # a moving target', "    if False:  # a moving target",
           ("tests/sim/test_beyond_world.py::"
            "test_a_clockwise_leader_circles_a_clockwise_moving_target_and_is_judged_so",),
           "a leader's radius error about a moving target is measured about where it started"),
    Mutant("python_law_skips_the_lag", "circnav_phys/sim/commands.py",
           "        if tau > 0.0:\n", "        if False:\n",
           ("tests/laws/test_python_law_corners.py::"
            "test_a_python_laws_command_goes_through_the_turn_rate_lag",),
           "a Python law's command is applied at once, without the agent's turn-rate lag"),
    Mutant("loaded_law_loses_its_time_limit", "circnav_phys/laws/registry.py",
           "return Law(obj.fn, obj.gains, obj.roles, obj.doc, obj.time_limit, name, source,",
           "return Law(obj.fn, obj.gains, obj.roles, obj.doc, TIME_LIMIT, name, source,",
           ("tests/laws/test_python_law_corners.py::"
            "test_a_law_loaded_by_name_keeps_its_own_time_limit",),
           "a Law loaded by import path or entry point gets the default time limit"),
    Mutant("law_returning_a_bool_accepted", "circnav_phys/sim/commands.py",
           "        if isinstance(value, bool) or not isinstance(value, int | float | np.floating",
           "        if not isinstance(value, int | float | np.floating",
           ("tests/laws/test_python_law_corners.py::"
            "test_a_law_returning_a_bool_ends_the_run_with_status_error",),
           "a law returning True runs on at 1 rad/s"),
    Mutant("snapshot_frame_twice", "circnav_phys/stepping.py",
           "    if len(record.t) and record.t[-1] == w.t:", "    if False:",
           ("tests/api/test_api_world.py::"
            "test_a_snapshot_of_a_run_recording_every_step_holds_each_frame_once",),
           "with recording.every 1 a snapshot repeats its last frame"),
    Mutant("removed_agent_in_the_error_columns", "circnav_phys/sweep/outcome.py",
           '        if not a["present_at_end"]:\n            continue\n', "",
           ("tests/sweep/test_sweep_structure.py::"
            "test_a_removed_agent_is_left_out_of_the_rows_error_columns",),
           "a removed agent's missing final error makes the row's error columns None"),
    # ---- driving agents from outside, reopened results, the RL environment (issue 24)
    Mutant("outside_command_unlimited", "circnav_phys/sim/commands.py",
           "        if abs(value) > limit:\n", "        if abs(value) > limit and False:\n",
           ("tests/api/test_api_commands.py",),
           "a command not from the compiled laws skips the turn-rate limit"),
    Mutant("observe_before_the_sample", "circnav_phys/stepping.py",
           "            w.sense_if_due()\n", "",
           ("tests/api/test_api_commands.py",),
           "observe() reads the last sample, not the one the next step takes first"),
    Mutant("observe_undelayed", "circnav_phys/stepping.py",
           "            w.prepare_guide()\n", "",
           ("tests/api/test_api_commands.py",),
           "observe() shows the previous step's delayed reading, not this step's"),
    Mutant("load_accepts_incomplete", "circnav_phys/results/load.py",
           "    missing = [n for n in dict.fromkeys((*DATA_FILES, *listed))"
           " if not (path / n).is_file()]\n", "    missing: list[str] = []\n",
           ("tests/results/test_result_load.py",),
           "Result.load does not check that the result set is complete"),
    Mutant("reward_without_contact_penalty", "circnav_phys/env/features.py",
           " - contact_penalty * step.contacts\n", "\n",
           ("tests/env/test_env.py",),
           "the default reward leaves out the contact penalty"),
    # the other published laws (issue 25, docs/laws.md)
    Mutant("gvf_direction_sign", "circnav_phys/laws/gvf_circle.py",
           "    s = -sigma\n", "    s = sigma\n",
           ("tests/laws/test_published_laws.py",),
           "gvf_circle circulates against sigma (tau = E n is clockwise for s = +1)"),
    Mutant("gvf_feedforward_dropped", "circnav_phys/laws/gvf_circle.py",
           "    u = theta_d_dot + k_n *", "    u = 0.0 * theta_d_dot + k_n *",
           ("tests/laws/test_published_laws.py",),
           "gvf_circle without the feed-forward theta_d' (H25-5)"),
    Mutant("lgvf_feedforward_sign", "circnav_phys/laws/lgvf.py",
           "                   + sigma * 2.0 * radius * speed * math.cos(phi)",
           "                   - sigma * 2.0 * radius * speed * math.cos(phi)",
           ("tests/laws/test_published_laws.py",),
           "lgvf's theta_d' (H25-9) with the radial term's sign flipped"),
    Mutant("pursuit_radius_without_pi", "circnav_phys/laws/cyclic_pursuit.py",
           "    return n * speed / (k * math.pi * d)", "    return n * speed / (k * d)",
           ("tests/laws/test_published_laws.py",),
           "the {n/d} polygon's radius n v / (k pi d) without pi"),
    # ---- verdicts for everything the simulator runs (issue 21)
    Mutant("commanded_run_judged_as_the_scenarios", "circnav_phys/results/result.py",
           "out = summary_dict(self.record, version(), self.scenario, outside=outside)",
           "out = summary_dict(self.record, version(), self.scenario)",
           ("tests/analysis/test_evidence_table.py",),
           "a run with turn rates commanded from outside claims the Euler boundary exact"),
    Mutant("gains_changed_judged_as_the_scenarios", "circnav_phys/results/result.py",
           "        if regained:  # the step's fixed points are not computed for a change of gains",
           "        if False:  # the step's fixed points are not computed for a change of gains",
           ("tests/analysis/test_evidence_table.py",),
           "a run whose gains World.set_gains changed claims the Euler boundary exact"),
    Mutant("obstacles_leave_the_boundary_exact", "circnav_phys/analysis/boundary.py",
           "    if s.obstacles:\n", "    if False:\n",
           ("tests/analysis/test_evidence_table.py",),
           "with obstacles the Euler step's boundary is called exact"),
    Mutant("turn_rate_column_against_the_leader", "circnav_phys/sweep/outcome.py",
           'if objective is None or objective["sync_leader"]:', "if True:",
           ("tests/analysis/test_objectives.py::"
            "test_a_sweep_of_the_orbits_reports_each_objectives_verdict",),
           "the sweep's max_turn_rate_error holds every follower to its leader's turn rate"),
    Mutant("figures_key_no_undrawn_radius", "circnav_phys/figures/marks.py",
           '        key.add(f"{who}: no desired radius drawn ({words})")', "        pass",
           ("tests/figures/test_objective_figures.py",),
           "an agent without an objective has no circle and the key does not say why"),
    # ---- issue 25: the published laws' compiled twins, compare's effort and settling
    Mutant("twin_gvf_direction_sign", "circnav_phys/sim/_kernels/published.py",
           "    s = -sigma\n", "    s = sigma\n",
           ("tests/sim/test_published_kernels.py",),
           "the compiled gvf_circle twin circulates against sigma"),
    Mutant("effort_u2_as_abs", "circnav_phys/sim/_kernels/motion.py",
           "            effort[c, 1] += u[c] * u[c] * dt\n",
           "            effort[c, 1] += abs(u[c]) * dt\n",
           ("tests/sweep/test_compare_columns.py",),
           "the effort's integral of u^2 dt is the integral of |u| dt"),
    Mutant("settling_at_the_last_violation", "circnav_phys/analysis/settling.py",
           "t[outside[-1] + 1]", "t[outside[-1]]",
           ("tests/sweep/test_compare_columns.py",),
           "time to converge is the last sample outside the tolerance, not the one after"),
    # ---- the YAML reader's own stack bound (found by the full test run: hypothesis
    # raises the recursion limit, and a 10,000-level document then parsed)
    Mutant("yaml_depth_follows_the_recursion_limit", "circnav_phys/validation.py",
           "    sys.setrecursionlimit(depth + frames)\n",
           "    sys.setrecursionlimit(max(old, depth + frames))\n",
           ("tests/scenario/test_fuzz.py::test_nesting_is_refused_whatever_the_recursion_limit",),
           "the reader's nesting bound is the interpreter's recursion limit, which callers raise"),
    Mutant("idle_filter_sets_the_boundary_aside", "circnav_phys/analysis/boundary.py",
           '            and (safety or {}).get("active_steps", 1) != 0):\n',
           '            and (safety or {}).get("active_steps", 1) is not None):\n',
           ("tests/analysis/test_evidence_table.py",),
           "a filter that changed no command still sets the Euler boundary aside (the literal"
           " law's slow escapes called converging with an idle filter)"),
    Mutant("yaml_depth_left_to_the_reader", "circnav_phys/validation.py",
           "    if _depth(data) > MAX_DEPTH:\n",
           "    if _depth(data) > 2 * MAX_DEPTH:\n",
           ("tests/scenario/test_fuzz.py::test_the_nesting_limit_is_the_same_for_every_reader_and_kind",),
           "the nesting limit is whatever the YAML reader has (none in PyYAML 6.0.3's libyaml)"),
    # ---- the backup filter's view (issue 22)
    Mutant("backup_reach_half", "circnav_phys/laws/safety.py",
           "    return r + 2.0 * (speed_i + speed_j) / turn_rate\n",
           "    return r + (speed_i + speed_j) / turn_rate\n",
           ("tests/laws/test_backup_bound.py",),
           "the backup's reach with one turning radius per agent instead of two"),
    Mutant("filter_entries_only_at_start", "circnav_phys/sim/_kernels/safety.py",
           "        if not (last > 0.0 and last == acc[c, A_STEPS]) and (",
           "        if not acc[c, A_STEPS] > 0.0 and (",
           ("tests/sim/test_backup_view.py",),
           "a pair entering the filter's view later is never counted uncertified"),
    Mutant("filter_seen_stamp_behind", "circnav_phys/sim/_kernels/safety.py",
           "= acc[c, A_STEPS] + 1.0  # this step's number",
           "= acc[c, A_STEPS]  # this step's number",
           ("tests/sim/test_backup_view.py",),
           "a neighbour's last-seen step recorded one behind: every neighbour enters anew"
           " at every step"),
    Mutant("filter_view_ignored", "circnav_phys/sim/_kernels/safety.py",
           "    if view > 0.0:\n        n_q = pos.shape[0]\n",
           "    if view > 1e300:\n        n_q = pos.shape[0]\n",
           ("tests/sim/test_backup_view.py",),
           "safety.range ignored: the filter reads the sensor's sightings whatever its view"),
    # ---- h21c: issue 21's leftovers (a leader that states its turn rate, the objective's
    # radii in World and the RL reward, gains in force after set_gains, effort written)
    Mutant("stated_rate_leader_not_modelled", "circnav_phys/analysis/boundary.py",
           "                    and not _states_its_rate(a, stated.get(a.id))})",
           "                    })",
           ("tests/analysis/test_evidence_table.py",),
           "a gvf_circle/lgvf leader again leaves its followers' boundary unused"),
    Mutant("stated_rate_any_direction", "circnav_phys/analysis/boundary.py",
           '    return (objective.turn_rate > 0) == (a.direction == "ccw")\n',
           "    return True\n",
           ("tests/analysis/test_evidence_table.py::"
            "test_a_leader_that_states_no_turn_rate_or_one_against_its_direction_is_not_modelled",),
           "a leader's stated turn rate against its direction is modelled as the formation's"),
    Mutant("formation_rate_ignores_the_stated_rate", "circnav_phys/sim/views.py",
           "        if stated is not None:\n            return abs(stated), stated\n",
           "        if False:\n            return abs(stated), stated\n",
           ("tests/analysis/test_evidence_table.py::"
            "test_the_formation_turns_at_the_rate_the_leaders_objective_states",),
           "the formation's radii from v_l / R_l whatever turn rate the leader states"),
    Mutant("a_star_of_the_scenarios_gains", "circnav_phys/analysis/convergence.py",
           "    g = r.gains.get(agent.id) or s.gains_for(agent)",
           "    g = s.gains_for(agent)",
           ("tests/analysis/test_evidence_table.py::"
            "test_after_set_gains_a_star_and_the_floor_are_of_the_gains_in_force",),
           "after set_gains, A* and the |A| floor of the scenario's gains"),
    Mutant("world_desired_radii_the_papers", "circnav_phys/stepping.py",
           "        return {aid: o.desired_radius for aid, o in"
           " self._world.objectives().items()}",
           "        return self._world.desired_radii()[0]",
           ("tests/env/test_env.py",),
           "World.desired_radii() gives the paper's radii, not each agent's objective's"),
    Mutant("reward_about_the_papers_radius", "circnav_phys/env/parallel.py",
           "        radii = objective_radius(w)", "        radii = w.formation_radii()",
           ("tests/env/test_env.py",),
           "the default reward measures the radius error about the paper's radius"),
    Mutant("summary_without_effort", "circnav_phys/results/summary.py",
           "        if aid in r.effort:", "        if False:",
           ("tests/results/test_summary_effort.py",),
           "summary.json leaves out the agents' turn-rate effort"),
    Mutant("load_forgets_effort", "circnav_phys/results/load.py",
           'for i, e in entries.items() if "effort" in e}',
           "for i, e in entries.items() if False}",
           ("tests/results/test_summary_effort.py",),
           "a reopened result has no effort though its summary.json holds it"),
    # ---- branch h23s (issue 23 item 2): the certified path for partly hidden disks
    Mutant("certified_drops_occluded_flag", "circnav_phys/sim/_kernels/rays.py",
           "            continue\n        if root <= max_range:\n            occluded = True\n",
           "            continue\n",
           ("tests/sim/test_certified_sensing.py",),
           "the certified path never flags an edge a nearer disk hides as occluded"),
    Mutant("certified_farther_disks_hide", "circnav_phys/sim/_kernels/rays.py",
           "        if dist[q] > dist[k]:\n            continue  # farther: never met first",
           "        if False:\n            continue  # farther: never met first",
           ("tests/sim/test_certified_sensing.py",),
           "farther disks taken to hide the candidate too: the certifying rays send it to"
           " real rays (the same reading, 55 rays instead of 4)"),
    # ---- h23p (issue 23): batched runs stepped whole (sim/batch.py, _kernels/batch.py
    # step_all) and pymunk stepped from compiled code (_kernels/chipmunk.py)
    Mutant("batch_whole_ignores_pymunk_touch", "circnav_phys/sim/_kernels/batch.py",
           "    if bad >= 0 or n_close > 0 or touched[i] != 0 or flags[F_OPEN] != 0:\n",
           "    if bad >= 0 or n_close > 0 or flags[F_OPEN] != 0:\n",
           ("tests/sim/test_batch_whole.py::"
            "test_a_touch_only_pymunk_saw_hands_the_step_to_python",),
           "a begin only pymunk saw (a tie at 2 R_s) never reaches the contact log"),
    Mutant("batch_whole_min_distance_time", "circnav_phys/sim/_kernels/batch.py",
           "        sc[S_MIN_T] = t + st.best[1] * sc[S_DT]\n",
           "        sc[S_MIN_T] = t_new + st.best[1] * sc[S_DT]\n",
           ("tests/sim/test_batch_whole.py::test_runs_stepped_whole_are_the_runs_alone",),
           "the smallest distance's time counted from the step's end, not its start"),
    Mutant("batch_whole_drops_switches", "circnav_phys/sim/_kernels/batch.py",
           "        if n_ev > 0 or n_sw > 0:\n", "        if n_ev > 0:\n",
           ("tests/sim/test_batch_whole.py::"
            "test_graph_switches_stepped_whole_are_logged_as_alone",),
           "a sample's graph switches are not handed to the switch log"),
    Mutant("batch_whole_senses_every_step", "circnav_phys/sim/_kernels/batch.py",
           "        sc[S_NEXT_SENSE] = t + sc[S_PERIOD]\n", "        sc[S_NEXT_SENSE] = t\n",
           ("tests/sim/test_batch_whole.py::test_runs_stepped_whole_are_the_runs_alone",),
           "a run with a sensing period senses at every step in a batch"),
    Mutant("pymunk_begin_not_flagged", "circnav_phys/sim/physics.py",
           "        self.begins.append((self._owner[sa], self._owner[sb]))\n"
           "        self.touched[0] = 1\n",
           "        self.begins.append((self._owner[sa], self._owner[sb]))\n",
           ("tests/sim/test_batch_whole.py::"
            "test_pymunk_stepped_from_compiled_code_is_the_wrappers_step",),
           "pymunk's begin callback does not tell the compiled step"),
    Mutant("chipmunk_positions_appended", "circnav_phys/sim/_kernels/chipmunk.py",
           "    numba.carray(_count_at(h[H_GET_FLOATS]), 1)[0] = 0  # Buffer.clear\n", "",
           ("tests/sim/test_batch_whole.py::"
            "test_pymunk_stepped_from_compiled_code_is_the_wrappers_step",),
           "the positions' buffer is not cleared: each step's are appended after it"),
    # ---- branch h23c: the first run's compile in two processes (issue 23 item 4)
    Mutant("cache_saves_unlocked", "circnav_phys/sim/_kernels/__init__.py",
           "        with cache_lock(self._cache_path):\n",
           "        with contextlib.nullcontext():\n",
           ("tests/sim/test_compile_cache.py",),
           "two processes saving into one kernel cache at once can pair a signature with"
           " another's code"),
    Mutant("warm_up_one_group", "circnav_phys/sim/warmup.py",
           "        i = min(range(len(groups)), key=done.__getitem__)\n",
           "        i = 0\n",
           ("tests/sim/test_warmup.py::"
            "test_the_entry_points_split_into_groups_of_about_equal_compile_time",),
           "the warm-up's split leaves the second process nothing to compile"),
    Mutant("warm_up_index_unread", "circnav_phys/sim/warmup.py",
           "        return key in cache._cache_file._load_index()\n",
           "        return True\n",
           ("tests/sim/test_warmup.py::"
            "test_the_expected_time_counts_only_the_parts_not_cached_yet",),
           "every entry point counts as cached: nothing is compiled ahead, the message is"
           " not shown"),
    Mutant("warm_up_wrong_signature", "circnav_phys/sim/warmup.py",
           '         "after_physics": (types.int64, types.boolean),\n',
           '         "after_physics": (types.int64, types.int64),\n',
           ("tests/sim/test_warmup.py::test_the_planned_signatures_are_those_the_world_calls",),
           "the warm-up compiles after_physics for a signature the world never calls"),
    Mutant("warm_up_no_second_process", "circnav_phys/sim/warmup.py",
           "            children = [_start(parts, group) for group in groups[1:]]\n",
           "            children = []\n",
           ("tests/sim/test_warmup_parallel.py",),
           "the second group is compiled by nobody ahead, then here in the tiny run"),
    Mutant("test_run_warm_up_threshold", "tests/conftest.py",
           "    if len(session.items) < WARM_UP_FROM or session.config.option.collectonly:\n",
           "    if len(session.items) <= WARM_UP_FROM or session.config.option.collectonly:\n",
           ("tests/sim/test_warmup.py::"
            "test_a_large_test_run_compiles_the_missing_kernels_first_and_a_small_one_does_not",),
           "a session of exactly WARM_UP_FROM tests does not compile first"),
    # branch h27a: the parent's rehearsal of a sweep's first batch (issue 23)
    Mutant("sweep_rehearsal_skipped", "circnav_phys/sweep/backends.py",
           '    if first and multiprocessing.get_start_method() == "fork" and not _rehearsed(',
           '    if False and multiprocessing.get_start_method() == "fork" and not _rehearsed(',
           ("tests/sweep/test_sweep_rehearsal.py::"
            "test_a_rehearsed_sweep_on_two_workers_writes_the_rows_of_each_sample_alone",),
           "the workers are forked without the rehearsal: each loads its kernels itself"),
    Mutant("sweep_rehearsal_without_the_judges_import", "circnav_phys/sweep/outcome.py",
           "        import scipy.optimize  # noqa: F401",
           "        import scipy  # noqa: F401",
           ("tests/sweep/test_sweep_rehearsal.py::"
            "test_after_the_rehearsal_a_batch_imports_and_loads_nothing_more",),
           "each worker still imports scipy.optimize in its first judged run"),
    Mutant("sweep_stop_unseen_in_rehearsal", "circnav_phys/sweep/backends.py",
           "        if stop():\n            return False\n    return True\n",
           "    return True\n",
           ("tests/sweep/test_sweep_rehearsal.py::"
            "test_a_stop_during_the_rehearsal_ends_the_sweep_without_forking",),
           "a stop during the rehearsal (a compile on a cold cache) waits for it to end"),
    # ---- branch h27b (issue 23 item 2): the large-N step's candidate search and sensing
    Mutant("candidates_within_takes_the_band", "circnav_phys/sim/_kernels/candidates.py",
           "        if d2 < r2 * (1.0 - 1e-9):\n            return True\n",
           "        if d2 <= r2 * (1.0 + 1e-9):\n            return True\n",
           ("tests/sim/test_candidate_search.py",),
           "the squared-distance test lists a point up to 1e-9 beyond the reach that hypot"
           " rules out"),
    # ---- session 31 (issue 23): the phases' scratch memory (_kernels/work.py)
    Mutant("scratch_never_taken", "circnav_phys/sim/_kernels/work.py",
           "    if at + size <= buf.shape[0]:\n",
           "    if at + size < 0:\n",
           ("tests/sim/test_scratch.py",),
           "every phase allocates its arrays afresh again (the results are the same: only the"
           " allocation count sees it)"),
    Mutant("graph_new_edges_left_stale", "circnav_phys/sim/_kernels/graph.py",
           "    new[:] = ABSENT\n", "",
           ("tests/sim/test_scratch.py",),
           "the graph's new edges start from what the scratch held: an absent column keeps"
           " an edge"),
    # ---- branch h28d: sensor.delay_start (what the laws read before a delay has passed)
    Mutant("delay_first_reading_not_clamped", "circnav_phys/sim/_kernels/delays.py",
           "    slot = _newest(stamps, max(k - delay, 0) if first else k - delay)\n",
           "    slot = _newest(stamps, k - delay)\n",
           ("tests/sim/test_delay_start.py::"
            "test_first_reading_reads_t_0s_inputs_until_one_is_a_delay_old",),
           "with first_reading a follower has no reading for 0 < t < d (only step 0's)"),
    Mutant("delay_first_reading_rate_a_step_late", "circnav_phys/sim/_kernels/delays.py",
           "        return rate_from_body and sampled\n", "        return False\n",
           ("tests/sim/test_delay_start.py::"
            "test_on_case1_hold_flies_straight_and_first_reading_turns_from_step_0",),
           "with first_reading the step-0 law reads its neighbour's rate as sensed (NaN),"
           " not the rate of the step as the undelayed law does"),
    Mutant("delay_first_reading_leader_holds", "circnav_phys/sim/_kernels/delays.py",
           "    arrived = k >= delay or first\n", "    arrived = k >= delay\n",
           ("tests/sim/test_delay_start.py::"
            "test_first_reading_reads_t_0s_inputs_until_one_is_a_delay_old",),
           "with first_reading a leader still has no target reading before t = d"),
)


@dataclass(frozen=True)
class Outcome:
    mutant: Mutant
    status: str
    """killed | survived | stale | timeout"""
    seconds: float
    detail: str = ""


def _copy_repo(dest: Path) -> None:
    ignore = shutil.ignore_patterns(".git", ".ci-venv", ".venv", "*.egg-info", "__pycache__",
                                    ".pytest_cache", ".ruff_cache", ".mypy_cache",
                                    ".hypothesis", "circnav-out", "build")
    shutil.copytree(ROOT, dest, ignore=ignore, dirs_exist_ok=True)


def _kernel_cache(copy: Path) -> Path:
    """The numba cache directory for the kernels' sources as they are now in ``copy``.
    Every kernel is stamped with all kernel sources (circnav_phys/sim/_kernels/__init__.py),
    so a mutant of one kernel invalidates every kernel's cache; in one shared directory
    the unmutated code would then be compiled again by the next mutant's tests (minutes
    each time). One directory per version of the sources keeps the unmutated code's
    compiled kernels across the mutants."""
    digest = hashlib.sha256()
    for path in sorted((copy / "circnav_phys" / "sim" / "_kernels").glob("*.py")):
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return copy / ".numba-cache" / digest.hexdigest()[:16]


def _pytest(copy: Path, tests: tuple[str, ...], timeout: float) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(copy), "PYTHONDONTWRITEBYTECODE": "1",
           "NUMBA_CACHE_DIR": str(_kernel_cache(copy))}
    cmd = [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider",
           "-m", "not slow", *tests]
    return subprocess.run(cmd, cwd=copy, env=env, capture_output=True, text=True,
                          timeout=timeout)


def _run_one(m: Mutant, copy: Path) -> Outcome:
    path = copy / m.file
    text = path.read_text()
    found = text.count(m.original)
    if found != 1:
        return Outcome(m, "stale", 0.0, f"original text found {found} times in {m.file}")
    stat = path.stat()
    start = time.perf_counter()
    try:
        path.write_text(text.replace(m.original, m.mutated))
        try:
            proc = _pytest(copy, m.tests, TIMEOUT)
        except subprocess.TimeoutExpired:
            return Outcome(m, "timeout", time.perf_counter() - start, f"> {TIMEOUT} s")
    finally:
        path.write_text(text)
        os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns))  # caches stay valid
    took = time.perf_counter() - start
    if proc.returncode == 0:
        return Outcome(m, "survived", took, "every listed test passed")
    last = [ln for ln in proc.stdout.splitlines() if ln.strip()][-1:] or ["(no output)"]
    return Outcome(m, "killed", took, last[0])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--only", action="append", default=[], metavar="NAME")
    p.add_argument("--list", action="store_true", help="print the catalogue and exit")
    p.add_argument("--jobs", type=int, default=2, help="mutants run at once (default 2)")
    args = p.parse_args(argv)
    chosen = [m for m in MUTANTS if not args.only or m.name in args.only]
    unknown = set(args.only) - {m.name for m in MUTANTS}
    if unknown:
        print(f"unknown mutant(s): {', '.join(sorted(unknown))}", file=sys.stderr)
        return 2
    if args.list:
        for m in chosen:
            print(f"{m.name}: {m.why} ({m.file}; caught by {', '.join(m.tests)})")
        return 0
    jobs = max(1, min(args.jobs, len(chosen)))
    with tempfile.TemporaryDirectory(prefix="circnav-mutants-") as tmp:
        copies = [Path(tmp) / f"copy{k}" for k in range(jobs)]
        for c in copies:
            _copy_repo(c)
        every_test = tuple(sorted({t for m in chosen for t in m.tests}))
        print(f"baseline: {len(every_test)} test files on the unmutated code ...", flush=True)
        base = _pytest(copies[0], every_test, 2 * TIMEOUT)
        if base.returncode != 0:
            print(base.stdout[-3000:], file=sys.stderr)
            print("the listed tests fail without any mutant: fix them first", file=sys.stderr)
            return 1
        free = list(copies)

        def work(m: Mutant) -> Outcome:
            copy = free.pop()
            try:
                return _run_one(m, copy)
            finally:
                free.append(copy)

        with ThreadPoolExecutor(max_workers=jobs) as pool:
            outcomes = []
            for o in pool.map(work, chosen):
                outcomes.append(o)
                print(f"  {o.status:>8}  {o.mutant.name}  ({o.seconds:.0f} s)  {o.detail}",
                      flush=True)
    killed = sum(o.status in ("killed", "timeout") for o in outcomes)
    print(f"\nmutation score: {killed}/{len(outcomes)} killed")
    bad = []
    for o in outcomes:
        if o.status == "survived":
            if o.mutant.harmless:
                print(f"  survivor (harmless: {o.mutant.harmless}): {o.mutant.name}")
            else:
                bad.append(o)
                print(f"  SURVIVOR: {o.mutant.name}: {o.mutant.why} ({o.mutant.file};"
                      f" expected to be caught by {', '.join(o.mutant.tests)})")
        elif o.status == "stale":
            bad.append(o)
            print(f"  STALE ENTRY: {o.mutant.name}: {o.detail}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
