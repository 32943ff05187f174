"""Monte Carlo robustness sweeps: many runs of one spec (or of many missions) under sampled
perturbations and seeds, on a local process pool or a Dask ``distributed`` cluster.

>>> from ltlabs.sweep import parse_vary
>>> parse_vary("friction-scale=0.2,1,5")
Vary(key='friction-scale', kind='grid', values=(0.2, 1, 5))
"""

from ltlabs.sweep.engine import default_workers, run_dask, run_pool
from ltlabs.sweep.runs import RESULT_KEYS, RunTask, apply_params, run_one
from ltlabs.sweep.study import (
    SWEEP_FORMAT,
    Vary,
    aggregate,
    by_label,
    comparable,
    make_tasks,
    parse_vary,
    write_results,
)

__all__ = [
    "RESULT_KEYS",
    "SWEEP_FORMAT",
    "RunTask",
    "Vary",
    "aggregate",
    "apply_params",
    "by_label",
    "comparable",
    "default_workers",
    "make_tasks",
    "parse_vary",
    "run_dask",
    "run_one",
    "run_pool",
    "write_results",
]
