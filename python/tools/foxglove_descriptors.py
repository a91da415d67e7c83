"""Writes crates/log/schemas/foxglove.*.fds: the FileDescriptorSets of the Foxglove schemas exo
logs (/tf, /log), serialized from the published foxglove-schemas-protobuf package.

    python python/tools/foxglove_descriptors.py

python/tests/test_foxglove.py checks the checked-in files still equal the package's.
"""

from pathlib import Path

from foxglove_schemas_protobuf import FrameTransforms_pb2, Log_pb2
from google.protobuf import descriptor_pb2

OUT = Path(__file__).resolve().parents[2] / "crates" / "log" / "schemas"


def file_descriptor_set(fd) -> descriptor_pb2.FileDescriptorSet:
    files = []

    def add(f):
        for d in f.dependencies:
            add(d)
        if f.name not in [x.name for x in files]:
            files.append(f)

    add(fd)
    s = descriptor_pb2.FileDescriptorSet()
    for f in files:
        p = descriptor_pb2.FileDescriptorProto()
        f.CopyToProto(p)
        s.file.append(p)
    return s


if __name__ == "__main__":
    for name, mod in (("FrameTransforms", FrameTransforms_pb2), ("Log", Log_pb2)):
        (OUT / f"foxglove.{name}.fds").write_bytes(
            file_descriptor_set(mod.DESCRIPTOR).SerializeToString())
