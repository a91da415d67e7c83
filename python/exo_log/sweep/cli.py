"""``python -m exo_log.sweep`` (``exo-sweep``): the arguments of ``exo sweep``, plus Ray's."""

from __future__ import annotations

import argparse
import os
import sys
from typing import List, Optional

from .binary import NoExoBinary, find_exo
from .driver import SweepError, run


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m exo_log.sweep",
        description="Run `exo sweep` as Ray tasks, one per trial, then gather its table "
                    "(DIR/results.csv, DIR/results.parquet, plots) on this machine. The grid "
                    "arguments are those of `exo sweep` and are passed to it unchanged.")
    g = p.add_argument_group("the sweep (as `exo sweep`)")
    g.add_argument("scenario", metavar="SCENARIO")
    g.add_argument("--param", action="append", required=True, metavar="PATH=START:STOP:N",
                   help="a swept profile field, N values from START to STOP (repeatable; the "
                        "grid is their product)")
    g.add_argument("--seeds", metavar="K", help="seeds per grid point [1]")
    g.add_argument("--seed0", metavar="S", help="first seed")
    g.add_argument("--duration", metavar="D", help="simulated duration of a trial, s")
    g.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                   help="a fixed profile field for every trial (repeatable)")
    g.add_argument("--profile", metavar="SUBJECT.toml",
                   help="subject profile of every trial (at the same path on every worker)")
    g.add_argument("--out", required=True, metavar="DIR",
                   help="the sweep directory: every worker must see the same path (docs/scale.md)")
    g.add_argument("--jobs", type=int, metavar="J",
                   help="trials in flight at most (default: as many as Ray has CPUs)")
    g.add_argument("--force", action="store_true", help="run trials that already have a row")
    g.add_argument("--retry-failed", action="store_true",
                   help="run the trials whose row says failed again")
    g.add_argument("--peer-timeout-ms", metavar="MS",
                   help="each trial's exo sim declares a silent controller hung after MS")
    r = p.add_argument_group("Ray")
    r.add_argument("--address", metavar="ADDR",
                   help="a Ray cluster (e.g. ray://head:10001, or auto); default: a local "
                        "Ray instance")
    r.add_argument("--num-cpus", type=int, metavar="N",
                   help="CPUs of the local instance (default: every CPU); not with --address")
    r.add_argument("--exo", metavar="PATH",
                   help="the exo binary, the same path on every worker (default: exo on PATH, "
                        "else target/release/exo or target/debug/exo of this repository)")
    r.add_argument("--max-retries", type=int, default=3, metavar="N",
                   help="retries of a failed task (a lost worker, exo killed) [3]")
    r.add_argument("--timeout", type=float, default=3600.0, metavar="S",
                   help="one attempt of a trial is killed after S seconds [3600]")
    r.add_argument("--init-timeout", type=float, default=120.0, metavar="S",
                   help="Ray must start or connect within S seconds [120]")
    return p


def grid_args(ns: argparse.Namespace) -> List[str]:
    """The ``exo sweep`` arguments that define the sweep (without ``--out``), in its syntax."""
    args = [ns.scenario]
    for spec in ns.param:
        args += ["--param", spec]
    if ns.seeds is not None:
        args += ["--seeds", ns.seeds]
    if ns.seed0 is not None:
        args += ["--seed0", ns.seed0]
    if ns.duration is not None:
        args += ["--duration", ns.duration]
    for spec in ns.set:
        args += ["--set", spec]
    if ns.profile is not None:
        args += ["--profile", ns.profile]
    if ns.peer_timeout_ms is not None:
        args += ["--peer-timeout-ms", ns.peer_timeout_ms]
    return args


def main(argv: Optional[List[str]] = None) -> int:
    p = parser()
    ns = p.parse_args(argv)
    if ns.address is not None and ns.num_cpus is not None:
        p.error("--num-cpus sizes a local Ray instance: not with --address")
    if ns.jobs is not None and ns.jobs < 1:
        p.error("--jobs must be at least 1")
    try:
        exo = find_exo(ns.exo)
    except NoExoBinary as e:
        print(f"exo-sweep: error: {e}", file=sys.stderr)
        return 3
    try:
        run(exo, grid_args(ns), ns.out, address=ns.address, num_cpus=ns.num_cpus,
            jobs=ns.jobs, max_retries=ns.max_retries, trial_timeout_s=ns.timeout,
            init_timeout_s=ns.init_timeout, force=ns.force, retry_failed=ns.retry_failed)
    except SweepError as e:
        print(f"exo-sweep: error: {e}", file=sys.stderr, flush=True)
        if e.hung:
            sys.stdout.flush()
            os._exit(e.status)
        return e.status
    return 0
