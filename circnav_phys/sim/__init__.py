"""The simulation: the world that steps a scenario on pymunk disks.

:mod:`.world` is the step (sense, graph, guide, actuate, physics, contacts, monitors),
built from :mod:`.arrays` (its state as arrays), :mod:`.views` (what it shows between
steps) and :mod:`.interventions` (what a user may change between steps). Beside it:
:mod:`.physics` (the pymunk space), :mod:`.sensor` and :mod:`.raycast` (the ray-cast
sensor), :mod:`.topology` (the nearest-neighbour graph), :mod:`.contacts` (the exact swept
contact test and the log), :mod:`.monitors`, :mod:`.recorder`, and :mod:`.records` (what a
run produces, as data). :mod:`.batch` steps many runs together (a sweep's batches), each
exactly as alone. The compiled kernels are in :mod:`._kernels`; :mod:`.warmup` compiles
them ahead of a run.

May import :mod:`circnav_phys.scenario`, :mod:`circnav_phys.laws` and
:mod:`circnav_phys.validation`; never the analysis, results, figures, sweeps or the CLI.
"""
