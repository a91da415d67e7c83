"""One trial, as a Ray task runs it on a worker: ``exo sweep … --trial ID``.

This module uses the standard library only and is sent to the workers by value (the driver
registers it with cloudpickle), so a worker needs Python, Ray and the ``exo`` binary, not this
package."""

from __future__ import annotations

import json
import os
import subprocess
from typing import List, Optional


class TrialLost(Exception):
    """The trial's ``exo`` ended without writing its row (killed, timed out, or failed before
    the trial ran): the task fails, and Ray retries it."""


def _tail(text: str, lines: int = 12) -> str:
    return "\n".join(text.strip().splitlines()[-lines:])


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
    """Runs the trial and returns its row (as ``exo`` wrote it, whatever its status: a trial
    that failed is a row with its error, not a lost task).

    ``command`` is ``[exo, "sweep", SCENARIO, …grid…, "--out", DIR]``. Without ``force`` an
    existing row is kept (``exo`` skips the trial): a retry after the row was written costs
    nothing and changes nothing; with ``force`` the retry replaces the row with its own."""
    argv = [*command, "--trial", trial_id] + (["--force"] if force else [])
    try:
        proc = subprocess.run(argv, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired as e:
        raise TrialLost(f"trial {trial_id}: exo ran longer than {timeout_s:g} s and was killed: "
                        f"{_tail(e.stderr or '') if isinstance(e.stderr, str) else ''}") from None
    except OSError as e:
        raise TrialLost(f"trial {trial_id}: cannot run {command[0]} on "
                        f"{os.uname().nodename}: {e}") from None
    row = read_row(row_path, trial_id)
    if row is None:
        raise TrialLost(f"trial {trial_id}: `exo sweep --trial` exited {proc.returncode} on "
                        f"{os.uname().nodename} without writing its row {row_path}: "
                        f"{_tail(proc.stderr)}")
    return row
