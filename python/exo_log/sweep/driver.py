"""The driver: ``exo sweep --list``, one Ray task per trial, then ``exo sweep --gather``."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional

from . import trial as trial_module
from .trial import read_row, tail


class SweepError(Exception):
    """The sweep could not be run or finished with lost trials; ``status`` is the exit status
    (docs/exit-codes.md): 1 a failure while running (Ray did not start, trials lost), or the
    status of the ``exo`` call that failed (2 usage, 3 bad input, 4 output …)."""

    def __init__(self, status: int, message: str, *, hung: bool = False):
        super().__init__(message)
        self.status = status
        #: Ray's start hung: its threads may keep the process alive, so exit without waiting.
        self.hung = hung


@dataclass
class Summary:
    """What a sweep did."""

    trials: int
    #: Trials whose row was there when their task ran (``exo`` skipped them: no --force): done
    #: by an earlier sweep, or by an earlier attempt of a retried task.
    skipped: int = 0
    #: Trials run by a Ray task, by the status of their row.
    statuses: Dict[str, int] = field(default_factory=dict)
    #: Trials whose task failed on every attempt (no row): id → error.
    lost: Dict[str, str] = field(default_factory=dict)
    #: Trials whose row a worker wrote but this machine does not see under DIR (not shared).
    unseen: List[str] = field(default_factory=list)
    #: Wall time of the Ray phase (tasks only: not the start of Ray, the list or the gather).
    wall_s: float = 0.0

    @property
    def ran(self) -> int:
        return sum(self.statuses.values())

    @property
    def trials_per_minute(self) -> float:
        return self.ran / self.wall_s * 60.0 if self.wall_s > 0 else 0.0


def _exo(command: List[str], step: str) -> subprocess.CompletedProcess:
    """Runs an ``exo sweep`` step on the driver."""
    try:
        return subprocess.run(command, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True)
    except OSError as e:
        raise SweepError(1, f"{step}: cannot run {command[0]}: {e}") from None


def _failed(proc: subprocess.CompletedProcess, step: str) -> SweepError:
    status = proc.returncode if 0 < proc.returncode < 256 else 1
    return SweepError(status, f"{step} exited {proc.returncode}: {tail(proc.stderr)}")


def list_trials(command: List[str]) -> List[dict]:
    """The sweep's trials, ``{id, params, seed}`` each, from ``exo sweep … --list``."""
    proc = _exo([*command, "--list"], "exo sweep --list")
    if proc.returncode != 0:
        raise _failed(proc, "exo sweep --list")
    trials = []
    for line in proc.stdout.splitlines():
        if line.strip():
            try:
                trials.append(json.loads(line))
            except json.JSONDecodeError as e:
                raise SweepError(1, f"exo sweep --list printed a line that is not JSON "
                                    f"({e}): {line!r}") from None
    return trials


class _RayStarter:
    """``ray.init`` bounded in time: Ray retries an unreachable cluster for minutes, and a
    sweep that cannot start should say so, not hang. The call runs on a thread that then stays
    alive until :meth:`stop`, because a local instance's processes are killed when the thread
    that started them ends (Linux's parent-death signal is per thread)."""

    def __init__(self, address: Optional[str], num_cpus: Optional[int], timeout_s: float):
        import ray

        self._ray = ray
        # No usage report leaves the machine from a local instance (Ray's own opt-out).
        os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
        kwargs = {"address": address, "logging_level": "warning"}
        if address is None:
            kwargs.update(num_cpus=num_cpus, include_dashboard=False)
        self._ready = threading.Event()
        self._stop = threading.Event()
        self._error: Optional[BaseException] = None

        def start():
            try:
                ray.init(**kwargs)
            except BaseException as e:  # reported on the caller's thread
                self._error = e
            self._ready.set()
            self._stop.wait()

        self._thread = threading.Thread(target=start, name="ray.init", daemon=True)
        self._thread.start()
        where = f"the cluster at {address}" if address else "a local Ray instance"
        if not self._ready.wait(timeout_s):
            raise SweepError(1, f"Ray did not start within {timeout_s:g} s ({where}): check "
                                "the address and that the cluster is up (`ray status`), or "
                                "raise --init-timeout", hung=True)
        if self._error is not None:
            e = self._error
            self._stop.set()
            raise SweepError(1, f"Ray did not start ({where}): {type(e).__name__}: {e}")

    def stop(self) -> None:
        self._ray.shutdown()
        self._stop.set()
        self._thread.join(30)


def _stderr(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def run(exo: str, grid: List[str], out: str, *, address: Optional[str] = None,
        num_cpus: Optional[int] = None, jobs: Optional[int] = None, max_retries: int = 3,
        trial_timeout_s: float = 3600.0, init_timeout_s: float = 120.0, force: bool = False,
        retry_failed: bool = False, gather: bool = True,
        progress: Callable[[str], None] = _stderr) -> Summary:
    """Runs the sweep ``exo sweep GRID --out OUT`` as Ray tasks and gathers its table.

    ``grid`` is the sweep's arguments without ``--out`` (``[SCENARIO, "--param", …, "--seeds",
    K, …]``), passed as they are to every ``exo`` call. Ray is started with ``address``
    (``None``: a local instance of ``num_cpus`` CPUs, every CPU by default) unless this process
    already called ``ray.init``. Each task asks for one CPU; ``jobs`` caps the tasks in flight
    (default: no cap, Ray schedules by CPUs). A task is retried ``max_retries`` times, and one
    attempt of ``exo`` is killed after ``trial_timeout_s``. Lost trials (no row after every
    attempt) raise a SweepError after the gather, which covers the rows present."""
    try:
        import ray
        from ray import cloudpickle
    except ImportError as e:
        raise SweepError(1, f"Ray is not installed ({e}): pip install './python[ray]', or "
                            "use the project's environment (python/requirements.txt pins "
                            "it)") from None

    out = os.path.abspath(out)
    command = [exo, "sweep", *grid, "--out", out]
    trials = list_trials(command)
    summary = Summary(trials=len(trials))
    rows_dir = os.path.join(out, "trials")

    def row_path(trial_id: str) -> str:
        return os.path.join(rows_dir, f"{trial_id}.json")

    # Every trial goes to `exo sweep --trial`, which checks the directory's manifest and skips a
    # trial that has its row (the one place that decides it); --retry-failed is --force for the
    # trials whose row says failed.
    todo = []
    for t in trials:
        row = read_row(row_path(t["id"]), t["id"])
        rerun = retry_failed and row is not None and row.get("status") != "ok"
        todo.append(dict(t, force=force or rerun))
    started = None
    if not ray.is_initialized():
        started = _RayStarter(address, num_cpus, init_timeout_s)
    try:
        _run_tasks(ray, cloudpickle, command, todo, row_path, summary, jobs=jobs,
                   max_retries=max_retries, trial_timeout_s=trial_timeout_s,
                   progress=progress)
    finally:
        if started is not None:
            started.stop()
    progress(f"exo sweep (ray): {summary.ran} trials run in {summary.wall_s:.1f} s "
             f"({summary.trials_per_minute:.1f} trials/min), {summary.skipped} had their row already, "
             f"{len(summary.lost)} lost; statuses {summary.statuses}")
    gathered = None
    if gather:
        gathered = _exo([*command, "--gather"], "exo sweep --gather")
        sys.stdout.write(gathered.stdout)
        sys.stdout.flush()
    if summary.unseen:
        raise SweepError(1, f"{len(summary.unseen)} trials wrote their row on a worker but "
                            f"this machine does not see it under {out} (e.g. "
                            f"{summary.unseen[0]}): --out must be a directory that every "
                            "node shares at the same path, or the rows must be copied there "
                            "before `exo sweep --gather` (docs/scale.md)")
    if summary.lost:
        lost = "; ".join(f"{k}: {v}" for k, v in sorted(summary.lost.items()))
        raise SweepError(1, f"{len(summary.lost)} of {len(trials)} trials lost after "
                            f"{max_retries} retries (no row): {lost}")
    if gathered is not None and gathered.returncode != 0:
        # As `exo sweep`: status 1 when a trial failed (its row says why) or has no row.
        raise _failed(gathered, "exo sweep --gather")
    return summary


def _run_tasks(ray, cloudpickle, command, todo, row_path, summary, *, jobs, max_retries,
               trial_timeout_s, progress) -> None:
    # The task's code travels with it: the workers need not have this package installed.
    cloudpickle.register_pickle_by_value(trial_module)
    task = ray.remote(trial_module.run_trial).options(
        num_cpus=1, max_retries=max_retries, retry_exceptions=True,
        name="exo-sweep-trial")
    # No trial finishing for this long means the tasks cannot run (no worker has a CPU, or
    # every worker is gone): a stalled sweep ends with an error rather than waiting forever.
    stall_s = trial_timeout_s * (max_retries + 1) + 60.0
    queue = list(reversed(todo))
    pending: Dict[object, str] = {}
    start = time.monotonic()
    done = 0
    while queue or pending:
        while queue and (jobs is None or len(pending) < jobs):
            t = queue.pop()
            ref = task.remote(command, t["id"], row_path(t["id"]), t["force"], trial_timeout_s)
            pending[ref] = t["id"]
        ready, _ = ray.wait(list(pending), num_returns=1, timeout=stall_s)
        if not ready:
            ids = ", ".join(sorted(pending.values()))
            raise SweepError(1, f"no trial finished in {stall_s:g} s (pending: {ids}); Ray has "
                                f"{ray.available_resources()} available")
        for ref in ready:
            trial_id = pending.pop(ref)
            done += 1
            try:
                result = ray.get(ref, timeout=60)
            except Exception as e:  # the task failed on every attempt
                summary.lost[trial_id] = f"{type(e).__name__}: {str(e).strip()[-400:]}"
                progress(f"exo sweep (ray): [{done}/{len(todo)}] {trial_id} lost: "
                         f"{summary.lost[trial_id]}")
                continue
            if "refused" in result:
                for other in pending:
                    ray.cancel(other)
                raise SweepError(int(result["refused"]),
                                 f"exo sweep --trial refused: {result['error']}")
            row = result["row"]
            if read_row(row_path(trial_id), trial_id) is None:
                summary.unseen.append(trial_id)
            if not result["ran"]:
                summary.skipped += 1
                continue
            status = str(row.get("status"))
            summary.statuses[status] = summary.statuses.get(status, 0) + 1
            elapsed = time.monotonic() - start
            eta = elapsed / done * (len(todo) - done)
            progress(f"exo sweep (ray): [{done}/{len(todo)}] {trial_id} {status} "
                     f"({float(row.get('wall_s') or 0):.1f} s), ETA {eta:.0f} s")
    summary.wall_s = time.monotonic() - start
