"""The checked-in .proto files are the schemas the logs embed."""

import importlib.util
from pathlib import Path

from google.protobuf import descriptor_pb2
from mcap.reader import make_reader

import exo_log

TOOLS = Path(__file__).resolve().parents[1] / "tools"


def _tool():
    spec = importlib.util.spec_from_file_location("proto_from_log", TOOLS / "proto_from_log.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _schemas(path):
    with open(path, "rb") as f:
        return {s.name: s for s in make_reader(f).get_summary().schemas.values()}


def test_checked_in_protos_match_the_embedded_descriptors(log_path):
    tool = _tool()
    schemas = _schemas(log_path)
    for schema, file in (("exo.SensorFrame", "log.proto"),
                         ("exo.RobotDescription", "robot_description.proto")):
        fds = descriptor_pb2.FileDescriptorSet.FromString(schemas[schema].data)
        want = (exo_log.PROTO_DIR / "exo" / file).read_text()
        assert tool.proto_text(fds) == want, (
            f"{file} differs from the descriptor in the log: regenerate it with "
            "python/tools/proto_from_log.py")


def test_every_exo_channel_shares_one_descriptor_set(log_path):
    schemas = _schemas(log_path)
    exo = [s for name, s in schemas.items() if name.startswith("exo.") and name != "exo.RobotDescription"]
    assert len(exo) == 6
    assert len({s.data for s in exo}) == 1
    fds = descriptor_pb2.FileDescriptorSet.FromString(exo[0].data)
    names = {m.name for f in fds.file for m in f.message_type}
    assert names == {"SensorFrame", "TorqueFrame", "DiagnosticsFrame", "TruthFrame", "Event",
                     "ControllerInput"}
