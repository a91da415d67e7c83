"""The Foxglove-native channels decode with Foxglove's published schemas
(foxglove-schemas-protobuf), not with the descriptors exo wrote."""

import xml.etree.ElementTree as ET
from pathlib import Path

from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.Log_pb2 import Log
from google.protobuf import descriptor_pb2
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

SCHEMAS = Path(__file__).resolve().parents[2] / "crates" / "log" / "schemas"


def _messages(path, topic):
    with open(path, "rb") as f:
        return [(s, m) for s, _c, m in make_reader(f).iter_messages(topics=[topic])]


def test_tf_decodes_as_foxglove_frame_transforms(log_path, expected):
    msgs = _messages(log_path, "/tf")
    assert len(msgs) == expected["ticks"] // 20, "50 Hz"
    assert msgs[0][0].name == "foxglove.FrameTransforms"
    for schema, m in msgs:
        tf = FrameTransforms()
        tf.ParseFromString(m.data)
        assert [t.child_frame_id for t in tf.transforms] == expected["tf_children"]
        for t in tf.transforms:
            stamp = t.timestamp.seconds * 10**9 + t.timestamp.nanos
            assert stamp == m.log_time
            q = t.rotation
            assert abs(q.x**2 + q.y**2 + q.z**2 + q.w**2 - 1.0) < 1e-6


def test_log_decodes_as_foxglove_log(log_path, expected):
    msgs = _messages(log_path, "/log")
    assert len(msgs) == expected["events"]
    levels = set()
    for _s, m in msgs:
        line = Log()
        line.ParseFromString(m.data)
        assert line.message
        assert line.timestamp.seconds * 10**9 + line.timestamp.nanos == m.log_time
        levels.add(Log.Level.Name(line.level))
    assert "INFO" in levels and "WARNING" in levels


def test_robot_description_is_the_urdf_and_names_the_tf_frames(log_path, expected):
    with open(log_path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        decoded = list(reader.iter_decoded_messages(topics=["/robot_description"]))
    assert len(decoded) == 1
    robot = ET.fromstring(decoded[0][3].data)
    links = [l.get("name") for l in robot.findall("link")]
    assert links == expected["tf_children"]


def test_embedded_foxglove_descriptors_are_the_published_ones():
    for name, cls in (("FrameTransforms", FrameTransforms), ("Log", Log)):
        ours = descriptor_pb2.FileDescriptorSet.FromString(
            (SCHEMAS / f"foxglove.{name}.fds").read_bytes())
        theirs = {}
        def add(fd):
            for d in fd.dependencies:
                add(d)
            p = descriptor_pb2.FileDescriptorProto()
            fd.CopyToProto(p)
            theirs[p.name] = p
        add(cls.DESCRIPTOR.file)
        assert {f.name: f for f in ours.file} == theirs, name
