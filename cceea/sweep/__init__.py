"""Sweeps: a base config, a grid of dotted keys and a number of seeds, run as many ordinary trainings.

``python -m cceea.sweep SWEEP.yaml [--jobs N] [--backend local|ray|slurm] [--address ADDR] [--dry-run]
[--out DIR]``. Each (run, seed) is one job that trains seed k of the run into
``results/<sweep>/<run>/seed_<k>/``, the same files ``python -m cceea.run`` of that run writes.
:mod:`cceea.sweep.spec` reads and expands sweep files (:func:`load_sweep`); :mod:`cceea.sweep.runner` runs them
(:func:`run_sweep`); :mod:`cceea.sweep.folder` reads a finished sweep folder back (:func:`read_sweep_folder`: its
runs, grid keys and finished seeds) for :func:`cceea.analysis.summary.summarize_sweep`.
"""

from cceea.sweep.folder import SweepFolder, SweepFolderError, read_sweep_folder
from cceea.sweep.runner import INDEX_FIELDS, SweepResult, job_states, run_sweep
from cceea.sweep.spec import Run, Sweep, SweepError, load_sweep, run_names

__all__ = ["load_sweep", "run_sweep", "read_sweep_folder", "run_names", "job_states", "Sweep", "Run", "SweepError",
           "SweepResult", "SweepFolder", "SweepFolderError", "INDEX_FIELDS"]
