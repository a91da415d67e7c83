#!/usr/bin/env python3
"""Check an exo MCAP log with the Python `mcap` package, independently of the Rust reader.

It verifies what a downstream tool (Foxglove, a Python analysis script) relies on:

* the file has a summary section and a footer (the writer finished), and the summary's
  statistics agree with the messages actually in the file, per channel;
* every channel is protobuf with a schema that is a valid FileDescriptorSet defining the
  channel's message (parsed here with a small protobuf reader, so no protobuf package is needed;
  if `google.protobuf` is installed every message is also decoded with it, as Foxglove would);
* every message decodes, and its `tick` field equals its log time in ms;
* log times never go backwards within a channel.

Usage: check_mcap.py FILE.mcap [--expect TOPIC=N ...] [--min TOPIC=N ...] [--allow-incomplete]
Prints a JSON report on stdout; exit status 0 if every check passed, 1 otherwise (the reasons
on stderr), 2 if the file cannot be opened or the `mcap` package is missing.
"""

import argparse
import json
import sys

try:
    from mcap.reader import make_reader
except ImportError:  # pragma: no cover - reported to the caller
    print("check_mcap.py: the Python `mcap` package is not installed (pip install mcap)", file=sys.stderr)
    sys.exit(2)

TICK_NS = 1_000_000
# Field number of `tick` in each exo message (crates/log/src/schema.rs).
TICK_FIELD = {
    "exo.SensorFrame": 2,
    "exo.TorqueFrame": 2,
    "exo.DiagnosticsFrame": 2,
    "exo.TruthFrame": 2,
    "exo.Event": 1,
}


def read_varint(buf, pos):
    value, shift = 0, 0
    while True:
        if pos >= len(buf):
            raise ValueError("message ends inside a varint")
        b = buf[pos]
        pos += 1
        value |= (b & 0x7F) << shift
        if not b & 0x80:
            return value, pos
        shift += 7
        if shift >= 70:
            raise ValueError("varint too long")


def fields(buf):
    """Yield (field number, wire type, value) of one protobuf message; raise on malformed input."""
    pos = 0
    while pos < len(buf):
        tag, pos = read_varint(buf, pos)
        number, wire = tag >> 3, tag & 7
        if number == 0:
            raise ValueError("field number 0")
        if wire == 0:
            value, pos = read_varint(buf, pos)
        elif wire == 1:
            value, pos = buf[pos : pos + 8], pos + 8
        elif wire == 2:
            n, pos = read_varint(buf, pos)
            value, pos = buf[pos : pos + n], pos + n
        elif wire == 5:
            value, pos = buf[pos : pos + 4], pos + 4
        else:
            raise ValueError(f"wire type {wire}")
        if pos > len(buf):
            raise ValueError("message ends inside a field")
        yield number, wire, value


def descriptor_messages(data):
    """Map 'package.Message' -> {field name: field number} from a serialized FileDescriptorSet."""
    out = {}
    for n, _, file_bytes in fields(data):
        if n != 1:
            continue
        package, messages = "", []
        for fn, _, v in fields(file_bytes):
            if fn == 2:
                package = v.decode()
            elif fn == 4:
                messages.append(v)
        for m in messages:
            name, flds = "", {}
            for mn, _, v in fields(m):
                if mn == 1:
                    name = v.decode()
                elif mn == 2:
                    fname, fnum = "", None
                    for dn, _, dv in fields(v):
                        if dn == 1:
                            fname = dv.decode()
                        elif dn == 3:
                            fnum = dv
                    flds[fname] = fnum
            out[f"{package}.{name}" if package else name] = flds
    return out


def protobuf_decoder(schema):
    """A google.protobuf message class for the schema, or None if the package is missing."""
    try:
        from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
    except ImportError:
        return None
    fds = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
    pool = descriptor_pool.DescriptorPool()
    for f in fds.file:
        pool.Add(f)
    desc = pool.FindMessageTypeByName(schema.name)
    return message_factory.GetMessageClass(desc)


def parse_pairs(pairs):
    out = {}
    for p in pairs or []:
        topic, _, n = p.partition("=")
        out[topic] = int(n)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file")
    ap.add_argument("--expect", action="append", metavar="TOPIC=N", help="exact message count")
    ap.add_argument("--min", action="append", metavar="TOPIC=N", help="minimum message count")
    ap.add_argument("--allow-incomplete", action="store_true", help="a missing summary is not an error")
    args = ap.parse_args()
    problems = []

    try:
        f = open(args.file, "rb")
    except OSError as e:
        print(f"check_mcap.py: {e}", file=sys.stderr)
        sys.exit(2)
    with f:
        reader = make_reader(f)
        summary = None
        try:
            summary = reader.get_summary()
        except Exception as e:  # a truncated file has no footer
            problems.append(f"summary/footer unreadable: {e}")
        if summary is None and not any(p.startswith("summary") for p in problems):
            problems.append("the file has no summary section")
        if summary is not None and summary.statistics is None:
            problems.append("the summary has no statistics record")
        if args.allow_incomplete:
            problems = []

        counts, last_time, decoders, schema_fields, schema_names = {}, {}, {}, {}, set()
        protobuf_checked = 0
        f.seek(0)
        stream = make_reader(f)
        try:
            for schema, channel, message in stream.iter_messages():
                topic = channel.topic
                counts[topic] = counts.get(topic, 0) + 1
                if channel.message_encoding != "protobuf" or schema is None or schema.encoding != "protobuf":
                    problems.append(f"{topic}: not a protobuf channel")
                    continue
                if schema.id not in schema_fields:
                    schema_names.add(schema.name)
                    msgs = descriptor_messages(schema.data)
                    if schema.name not in msgs:
                        problems.append(f"{topic}: schema {schema.name} not defined in its descriptor set")
                    schema_fields[schema.id] = msgs.get(schema.name, {})
                    decoders[schema.id] = protobuf_decoder(schema)
                if message.log_time < last_time.get(topic, 0):
                    problems.append(f"{topic}: log time goes backwards at sequence {message.sequence}")
                last_time[topic] = message.log_time
                try:
                    tick = None
                    for n, w, v in fields(message.data):
                        if n == TICK_FIELD.get(schema.name) and w == 0:
                            tick = v
                    if tick is not None and tick * TICK_NS != message.log_time:
                        problems.append(f"{topic}: tick {tick} but log time {message.log_time} ns")
                    if decoders[schema.id] is not None:
                        decoders[schema.id].FromString(message.data)
                        protobuf_checked += 1
                except Exception as e:
                    problems.append(f"{topic}: message {message.sequence} does not decode: {e}")
        except Exception as e:
            if not args.allow_incomplete:
                problems.append(f"reading messages stopped: {e}")

        if summary is not None and summary.statistics is not None:
            by_topic = {}
            for cid, n in summary.statistics.channel_message_counts.items():
                ch = summary.channels.get(cid)
                if ch is not None:
                    by_topic[ch.topic] = by_topic.get(ch.topic, 0) + n
            for topic in set(by_topic) | set(counts):
                if by_topic.get(topic, 0) != counts.get(topic, 0):
                    problems.append(
                        f"{topic}: summary says {by_topic.get(topic, 0)} messages, file has {counts.get(topic, 0)}"
                    )

        for topic, n in parse_pairs(args.expect).items():
            if counts.get(topic, 0) != n:
                problems.append(f"{topic}: {counts.get(topic, 0)} messages, expected {n}")
        for topic, n in parse_pairs(args.min).items():
            if counts.get(topic, 0) < n:
                problems.append(f"{topic}: {counts.get(topic, 0)} messages, expected at least {n}")

    # Keep the report short: the same problem on every message is one problem.
    unique = list(dict.fromkeys(problems))
    report = {
        "file": args.file,
        "summary": summary is not None,
        "messages": counts,
        "schemas": sorted(schema_names),
        "protobuf_decoded": protobuf_checked,
        "ok": not unique,
        "problems": unique[:20],
    }
    print(json.dumps(report, indent=2, sort_keys=True))
    for p in unique[:20]:
        print(f"check_mcap.py: {p}", file=sys.stderr)
    sys.exit(0 if not unique else 1)


if __name__ == "__main__":
    main()
