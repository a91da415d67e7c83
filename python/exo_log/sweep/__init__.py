"""The parameter sweep of ``exo sweep``, run as Ray tasks: one task per trial, on one machine
or a cluster (docs/scale.md).

``exo sweep`` owns the sweep: the grid, the trial ids, the row and the MCAP of each trial, the
manifest that refuses a directory of another sweep, and the table and plots. This driver only
distributes it, in three steps, each an ``exo`` call:

1. ``exo sweep … --list``: the trials, as JSON lines ``{id, params, seed}``;
2. one Ray task per trial, running ``exo sweep … --trial ID`` on a worker; the trial writes its
   own row ``DIR/trials/ID.json`` and log ``DIR/trials/ID.mcap``, atomically. A task that
   fails (its worker lost, ``exo`` killed or gone without writing the row) is retried by Ray
   (``max_retries``), and the retry writes the same file: a trial has one row however often it
   ran;
3. ``exo sweep … --gather`` on the driver: ``DIR/results.csv``, ``DIR/results.parquet`` and the
   plots, from the rows, the same table ``exo sweep`` makes.

    python -m exo_log.sweep knee-swing --param compensation.left_knee.inertia.gain=-0.2:0:5 \\
        --seeds 4 --duration 5 --out out/sweep            # a local Ray instance
    python -m exo_log.sweep … --address ray://head:10001  # a cluster

The module is ``exo_log.sweep`` (the distribution is one flit module, ``exo_log``), also
installed as the ``exo-sweep`` command.
"""

from .binary import find_exo
from .driver import SweepError, run

__all__ = ["find_exo", "run", "SweepError"]
