"""Which ``exo`` binary the sweep calls."""

from __future__ import annotations

import os
import shutil
from pathlib import Path
from typing import Optional

#: The repository root, when this package runs from its source tree (python/exo_log/sweep).
_REPO = Path(__file__).resolve().parents[3]


class NoExoBinary(Exception):
    """No ``exo`` binary was found, or the one named is not an executable file."""


def find_exo(explicit: Optional[str] = None) -> str:
    """The ``exo`` binary: ``explicit`` (``--exo``) if given, else ``exo`` on ``PATH``, else
    ``target/release/exo`` then ``target/debug/exo`` of the repository this package runs from.

    The path is made absolute: on a cluster every worker runs the same path, so it must be one
    that every node has (docs/scale.md)."""
    if explicit is not None:
        path = Path(explicit)
        if not (path.is_file() and os.access(path, os.X_OK)):
            raise NoExoBinary(f"--exo {explicit}: not an executable file")
        return str(path.resolve())
    on_path = shutil.which("exo")
    if on_path:
        return str(Path(on_path).resolve())
    for build in ("release", "debug"):
        path = _REPO / "target" / build / "exo"
        if path.is_file() and os.access(path, os.X_OK):
            return str(path)
    raise NoExoBinary(
        "no exo binary: pass --exo PATH, put exo on PATH, or build it "
        "(cargo build --release -p exo-cli --bin exo)"
    )
