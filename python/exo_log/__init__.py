"""Load exo MCAP logs into pandas, as pyulog does for PX4 logs.

>>> import exo_log
>>> tables = exo_log.load("walk.mcap")
>>> tables["/sensor"][["time_s", "angle.left_hip"]]

Every message is decoded through ``mcap`` and ``mcap-protobuf-support`` with the schema the
log itself carries (a ``FileDescriptorSet`` per channel), so logs written before a field was
added load too (the field is then absent). Columns are named as in Foxglove plots: a per-joint
array ``angle`` becomes ``angle.left_hip`` … ``angle.right_knee``, a per-leg one
``frf_heel.left``, ``frf_heel.right``; enums are their integer codes. Each table starts with
``time_s``, the log time in seconds (simulated time: 1 tick = 1 ms).
"""

from __future__ import annotations

from pathlib import Path
from typing import Dict, Iterable, Optional

__all__ = ["load", "metadata", "JOINTS", "LEGS", "PROTO_DIR"]
__version__ = "0.1.0"

JOINTS = ("left_hip", "left_knee", "right_hip", "right_knee")
LEGS = ("left", "right")
SAGITTAL = ("forward", "up")
#: The checked-in ``.proto`` files of the exo channels.
PROTO_DIR = Path(__file__).parent / "proto"


def _element(field: str, i: int, n: int) -> str:
    if n == 4:
        return JOINTS[i]
    if n == 2 and field in ("stabiliser_force", "pelvis_position"):
        return SAGITTAL[i]
    if n == 2:
        return LEGS[i]
    return str(i)


def _repeated(fd) -> bool:
    # protobuf >= 6 has `is_repeated`; older versions only `label`.
    if hasattr(fd, "is_repeated"):
        return bool(fd.is_repeated)
    return fd.label == fd.LABEL_REPEATED


def _flatten(msg, row: dict, prefix: str = "") -> None:
    """One column per scalar or array element; nested messages get dotted names."""
    for fd in msg.DESCRIPTOR.fields:
        name = prefix + fd.name
        value = getattr(msg, fd.name)
        if _repeated(fd):
            values = list(value)
            if values and fd.type == fd.TYPE_MESSAGE:
                for i, v in enumerate(values):
                    _flatten(v, row, f"{name}.{i}.")
                continue
            for i, v in enumerate(values):
                row[f"{name}.{_element(fd.name, i, len(values))}"] = v
        elif fd.type == fd.TYPE_MESSAGE:
            _flatten(value, row, name + ".")
        elif fd.type == fd.TYPE_BYTES:
            continue  # reserved bytes: zero by contract
        else:
            row[name] = value


def load(path, topics: Optional[Iterable[str]] = None) -> Dict[str, "pandas.DataFrame"]:
    """Every channel of the log at ``path`` as a DataFrame, keyed by topic.

    ``topics`` limits the channels read (default: all). A truncated log loads as far as
    Python's ``mcap`` reads it.
    """
    import pandas as pd
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    rows: Dict[str, list] = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _schema, channel, message, proto in reader.iter_decoded_messages(
            topics=list(topics) if topics is not None else None, log_time_order=False
        ):
            row = {"time_s": message.log_time / 1e9}
            _flatten(proto, row)
            rows.setdefault(channel.topic, []).append(row)
    return {topic: pd.DataFrame(r) for topic, r in rows.items()}


def metadata(path) -> Dict[str, str]:
    """The run metadata (``exo.run``): scenario, assist, seed, profile_toml, log_format, …"""
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        for record in make_reader(f).iter_metadata():
            if record.name == "exo.run":
                return dict(record.metadata)
    return {}
