"""One trial, as a Ray task runs it on a worker: ``exo sweep … --trial ID``.

This module uses the standard library only and is sent to the workers by value (the driver
registers it with cloudpickle), so a worker needs Python, Ray and the ``exo`` binary, not this
package."""

from __future__ import annotations

import json
import os
import signal
import subprocess
from typing import List, Optional


#: `exo` statuses that no retry changes (docs/exit-codes.md): a bad command line, bad input, or
#: an output it cannot write, such as a sweep directory that holds another sweep's manifest.
REFUSED = (2, 3, 4)


class TrialLost(Exception):
    """The trial's ``exo`` ended without writing its row (killed, timed out, or failed before
    the trial ran): the task fails, and Ray retries it."""


def tail(text: str, lines: int = 12) -> str:
    """The end of a command's stderr: where it says what went wrong."""
    return "\n".join(text.strip().splitlines()[-lines:])


def _run(argv: List[str], timeout_s: float):
    """Runs ``argv`` in a process group of its own; its status and stderr. Past ``timeout_s``
    the whole group (``exo``, its ``exo sim`` and controller) gets SIGTERM, on which
    ``exo sim`` stops and finalises its log, then SIGKILL 10 s later; then TimeoutExpired."""
    proc = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        _, stderr = proc.communicate(timeout=timeout_s)
        return proc.returncode, stderr
    except subprocess.TimeoutExpired:
        for sig, grace in ((signal.SIGTERM, 10.0), (signal.SIGKILL, None)):
            try:
                os.killpg(proc.pid, sig)
            except ProcessLookupError:
                break
            try:
                proc.communicate(timeout=grace)
                break
            except subprocess.TimeoutExpired:
                continue
        raise


def read_row(path: str, trial_id: str) -> Optional[dict]:
    """The row of a trial, or None if it has none. Rows are written atomically (renamed into
    place), so a row that exists is complete; one that does not read, or names another trial,
    is no row (as ``exo sweep`` reads it: the trial runs again and replaces it)."""
    try:
        with open(path, encoding="utf-8") as f:
            row = json.load(f)
    except (OSError, ValueError):
        return None
    return row if isinstance(row, dict) and row.get("id") == trial_id else None


def run_trial(command: List[str], trial_id: str, row_path: str, force: bool,
              timeout_s: float) -> dict:
    """Runs the trial and returns ``{"row": …, "ran": …}``: its row as ``exo`` wrote it,
    whatever its status (a trial that failed is a row with its error, not a lost task), and
    whether this call ran it (``exo`` skips a trial that has a row, unless ``force``); or
    ``{"refused": STATUS, "error": …}`` when ``exo`` refused it with a status in
    :data:`REFUSED`.

    ``command`` is ``[exo, "sweep", SCENARIO, …grid…, "--out", DIR]``. Without ``force`` an
    existing row is kept: a retry after the row was written costs nothing and changes nothing;
    with ``force`` the retry replaces the row with its own."""
    argv = [*command, "--trial", trial_id] + (["--force"] if force else [])
    before = _identity(row_path)
    try:
        returncode, stderr = _run(argv, timeout_s)
    except subprocess.TimeoutExpired:
        raise TrialLost(f"trial {trial_id}: exo ran longer than {timeout_s:g} s on "
                        f"{os.uname().nodename} and was stopped") from None
    except OSError as e:
        raise TrialLost(f"trial {trial_id}: cannot run {command[0]} on "
                        f"{os.uname().nodename}: {e}") from None
    if returncode in REFUSED:
        # Retrying cannot help: report it to the driver, which stops the sweep.
        return {"refused": returncode, "error": f"trial {trial_id}: {tail(stderr)}"}
    row = read_row(row_path, trial_id)
    if row is None:
        raise TrialLost(f"trial {trial_id}: `exo sweep --trial` exited {returncode} on "
                        f"{os.uname().nodename} without writing its row {row_path}: "
                        f"{tail(stderr)}")
    # A row is replaced by a rename: the same file means `exo` skipped the trial.
    return {"row": row, "ran": _identity(row_path) != before}


def _identity(path: str):
    try:
        st = os.stat(path)
    except OSError:
        return None
    return (st.st_dev, st.st_ino, st.st_mtime_ns)
