"""Benchmarks: ``python -m cceea.bench [--quick] [--json FILE] [--reps N] [--sections LIST] [--seed S] [--peer PATH]``.

Prints one table per section and writes every figure, the machine, the date and the exact command to a
JSON file (default ``bench.json`` in the current folder). Sections (``--sections`` picks a comma-separated
subset; all by default):

``kernels``
    Microseconds per call in a 10-rover, 18-POI, 3-type, coupling-3, 30-step world (30 x 30, radii 2..5,
    hidden 10): one rollout, G, D (one agent) and D++ (one agent, 2 partners), each through its checked
    wrapper (which validates its inputs) and through its jitted core (``.jitted``). The trajectory is the
    rollout of the first seeded random team that scores (G > 0, some rover with D > 0), so D does not
    short-circuit on a trajectory that observes nothing.
``generation``
    Milliseconds per CCEA generation, serial backend, under ``kernel.precision: exact`` and ``fast`` side by
    side (the two runs step in turn, generation by generation, so they share the background load): (a) the
    anchor configuration (8 rovers, 10 POIs of observation radius 3, one type, coupling 3, 25 steps, 100 x 100
    world, population 40, D++ with the standard selector), with its ratio to the lab's pure-Python peer
    (zerbeln/RoverDomain) per generation and per team evaluated, and its floor (:mod:`~cceea.bench.floor`: the
    generation's arithmetic at this CPU's measured operation costs); and (b) the paper size (18 rovers, 10
    POIs, 3 types, coupling 3, 30 steps, population 50, D++ with exact DMCS). A generation evaluates the
    parents and offspring of every population once (``teams_per_individual`` 1, so 2 x population teams).
    ``evaluation.eval_every`` is set beyond the run, so scoring the champion on the test worlds is excluded;
    its cost (one :meth:`domains.rover.RoverDomain.score` on the 10 test worlds) is reported on its own.
    Each configuration is also timed as a user meets it (``run_counted``): trained through
    :func:`cceea.running.api.train` (what ``python -m cceea.run`` calls; serial, 1 worker) into a temporary
    folder, the median of ``progress.csv``'s ``seconds`` after the warm-up generations, with the bench's loop
    stepped in turn for a paired ratio, and once more with the champion scored every generation
    (``eval_every`` 1, the default). The ratio to the peer that the 1000x target judges is the run-counted
    one, per team evaluated. With ``--peer PATH`` (a checkout of zerbeln/RoverDomain) the peer's D++
    generation is timed in this run, before the project's, on the anchor's generation-0 world: its own
    training loop in a subprocess (:mod:`~cceea.bench.peer`), the median of 10 timed generations (5 with
    ``--quick``, at most ``--reps``) after one warm-up one. Without it, the stored figure (1.0 s a generation
    for 40 teams; its date and source are in docs/guide/performance.md) stands in, labelled as stored.
``parallel``
    The speedup of the multiprocess backend with 2 workers over serial on (b), under both precisions: the
    median of 5 paired measurements (fresh runs and pool each; a measurement's speedup is the ratio of its
    serial and pooled median generations). Beside it, where a pooled generation's time goes (medians over
    the generations): the parent's serial rest, its breeding and own chunk, its wait for the worker, the
    worker's busy and idle time, the teams each side plays and their cost per team against serial, the
    bytes sent to the workers (they keep their populations and receive survivor indices), whether each
    process had a core while it worked (CPU over busy time; the VM's steal time), and the ceiling a perfect
    split of the teams at the serial cost per team would give. And what the machine gives at the time: two
    independent forked copies of the run stepping serially at once against one alone, 5 times in turn
    (``2 x alone / slower copy``; 2 on two free cores).
``overhead``
    The cost of exact DMCS over the uniform selector on (b).
``nuts``
    One pymc NUTS refresh of an 18-rover DMCS posterior with some evidence (first call, which builds and
    compiles the model, and later calls), and one exact posterior draw ``sample_team(2, rng)``.
``scaling``
    Generation time (serial, D++ with the uniform selector, population 20, otherwise (b)) against rovers
    (9 to 81), POIs, types and steps, exact and fast stepped in turn at each point, with the exponent ``b``
    of ``time ~ size^b`` fitted per axis and precision (least squares of log time against log size); the
    exact rollout of each point is also given per step and per rover-object pair,
    ``time / (steps * N * (N + P))``, which should stay about constant.
``learners``
    Each registered learner's update (one ``ask`` and one ``tell`` for 18 rovers x 192 genes, 100 candidates
    per rover where the population can be set; cma at its default 19), against the GA's; the same updates of
    snes, pgpe and openai_es as paper-size runs make them, stepped in turn with the GA's (target: no costlier
    than the GA's breeding, per paired generation); and a serial paper-size generation (uniform D++) with
    each (:mod:`~cceea.bench.learners`).
``pg``
    The policy gradient at the paper's size (uniform D++, pg's defaults): REINFORCE's episodes per second
    as a ``cceea run`` counts them, with a GA run stepped between its generations, under each kernel
    precision; REINFORCE, PPO, ``credit: step``, REINFORCE and PPO under ``fast``, and the GA paired
    iteration by iteration (the update's share, the rollouts' time, step over episode credit, PPO's
    arithmetic floor under each precision); 2 workers; and the same Gaussian policy stepped
    through the PettingZoo env in a Python loop (:mod:`~cceea.bench.pg`; targets: REINFORCE at least 4 500
    episodes a second as a run counts them, PPO's update at most 35% of its iteration, ``credit: step`` at
    most 1.5x ``credit: episode``, at least 20x that loop).
``throughput``
    Environment steps and agent steps a second per core for every learner (ga, snes, openai_es, pgpe, cma,
    pg REINFORCE and PPO) under both precisions at the anchor and the paper size, as a ``cceea run``
    counts them (``progress.csv``'s ``env_steps``, ``episodes`` and ``seconds``: a team episode of S steps
    with N rovers is S environment steps and N x S agent steps), beside the public anchors of VMAS, MPE and
    PufferLib with their sources (:mod:`~cceea.bench.throughput`).

Method. Every figure is the median of several repetitions, with the count in the table (``n``) and the JSON
(``reps``). A microbenchmark repetition is a loop of calls long enough to time (the per-call time is the loop
time over its calls; the garbage collector is off during loops, as in :mod:`timeit`). Generation figures are
the median over the timed generations (20 by default, 10 with ``--quick``), after a few untimed warm-up
generations. Consecutive generations differ in workload (the trajectories change as the policies do), so
every comparison runs the same seed over the same generation range: ``parallel`` steps a serial and a pooled
copy of one run in turn, generation by generation (they compute identical generations, which is checked);
``overhead`` steps a DMCS run and, from the DMCS run's own state at the start of each generation, a uniform
one (same populations, world and teams; only the partner draws differ), so both evaluate the same
rollouts. Their ratios are paired per generation, so background load that drifts affects both sides alike.

Compile time is excluded from every figure and reported on its own as the first call in this process of each
kernel (or the ``warm_up()`` and first generation of a Coevolution; the first kernel of a process also pays
numba's one-time start-up): numba's on-disk cache (``cache=True``) makes that a load
rather than a compilation when the cache is warm, and the table says which (cache hits and misses). Timings
use :func:`time.perf_counter`. ``--quick`` runs fewer repetitions and NUTS with 200 draws, 200 tuning steps
and 2 chains (the full run uses pymc's defaults here, 1000/1000/3), in well under a minute; the full run
takes a few minutes. Bad options print one line and exit with status 2.

Layout: :mod:`~cceea.bench.settings` (sections, targets, repetitions), :mod:`~cceea.bench.measure` (timing),
:mod:`~cceea.bench.configs`, :mod:`~cceea.bench.machine`, :mod:`~cceea.bench.table` (the renderer), one module
per section (:mod:`~cceea.bench.kernels`, ``generation`` with :mod:`~cceea.bench.floor` and
:mod:`~cceea.bench.peer` (its driver :mod:`~cceea.bench.peer_driver` runs in the peer's subprocess),
``parallel``, ``overhead``, ``nuts``, ``scaling``, ``learners``, ``pg``, ``throughput``, each with its ``bench_*``
measurement and ``table_*`` rendering) and :mod:`~cceea.bench.cli`. ``python -m cceea.bench.summary FILE...``
(:mod:`~cceea.bench.summary`) turns one or more of the JSON files into the tables of docs/guide/performance.md.
"""

from __future__ import annotations

from cceea.bench.cli import build_parser, main, run_benchmarks
from cceea.bench.configs import anchor_config, paper_config, scaling_config
from cceea.bench.generation import bench_generation
from cceea.bench.kernels import bench_kernels
from cceea.bench.machine import machine_info
from cceea.bench.measure import time_calls
from cceea.bench.nuts import bench_nuts
from cceea.bench.overhead import bench_overhead
from cceea.bench.parallel import bench_parallel
from cceea.bench.scaling import bench_scaling
from cceea.bench.settings import SECTIONS, Settings, make_settings

__all__ = [
    "SECTIONS",
    "Settings",
    "main",
    "build_parser",
    "make_settings",
    "machine_info",
    "time_calls",
    "anchor_config",
    "paper_config",
    "scaling_config",
    "bench_kernels",
    "bench_generation",
    "bench_parallel",
    "bench_overhead",
    "bench_nuts",
    "bench_scaling",
    "run_benchmarks",
]
