"""The paper's analysis: what the theorems promise for a scenario, and whether a run met it.

:mod:`.checks` evaluates the theorems' conditions at t = 0 (``circnav check``), with
:mod:`.report` formatting them and :mod:`.hints` suggesting a mend for a failed one;
:mod:`.equilibrium` and :mod:`.step_equilibrium` compute the follower pairs' formations of
the continuous law and of the simulated Euler step, :mod:`.delayed_equilibrium` those of
the step with a sensing delay, and :mod:`.boundary` says which of them describes a
scenario's step; :mod:`.convergence` judges a finished run, and :mod:`.settling` measures
its time to converge and turn-rate effort (``circnav compare``).

May import the simulation (a check runs the world for its t = 0 state), the scenario and
the laws; never the results, figures, sweeps or the CLI.
"""
