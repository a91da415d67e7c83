import struct

import exo_log


def f32(x):
    """The float32 value of a float, as the frames hold it."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


def test_every_channel_is_a_dataframe_with_a_time_column(log_path, expected):
    tables = exo_log.load(log_path)
    for topic in ("/sensor", "/torque", "/diagnostics", "/truth", "/events", "/tf", "/log",
                  "/robot_description"):
        assert topic in tables, topic
        assert tables[topic].columns[0] == "time_s"
    assert len(tables["/sensor"]) == expected["ticks"]
    assert len(tables["/truth"]) == expected["ticks"]
    assert len(tables["/events"]) == expected["events"]


def test_values_are_the_written_float32_bits(log_path, expected):
    sensor = exo_log.load(log_path, topics=["/sensor"])["/sensor"]
    for frame in expected["sensor"]:
        row = sensor[sensor["tick"] == frame["tick"]].iloc[0]
        assert row["time_s"] == frame["tick"] / 1000.0
        for j, joint in enumerate(exo_log.JOINTS):
            got = row[f"angle.{joint}"]
            want = struct.unpack("<f", struct.pack("<I", frame["angle_bits"][j]))[0]
            assert struct.pack("<f", got) == struct.pack("<f", want), (joint, got, want)
        for leg, side in enumerate(exo_log.LEGS):
            assert row[f"frf_heel.{side}"] == f32(frame["frf_heel"][leg])


def test_metadata_names_the_run(log_path):
    meta = exo_log.metadata(log_path)
    assert meta["scenario"] == "python-test"
    assert meta["log_format"] == "4"
    assert int(meta["start_unix_ns"]) > 1_600_000_000 * 10**9


def test_the_compact_profile_keeps_sensor_and_torque_at_1khz(compact_log_path, expected):
    tables = exo_log.load(compact_log_path)
    assert len(tables["/sensor"]) == expected["ticks"]
    assert len(tables["/torque"]) == expected["ticks"]
    assert "/diagnostics" not in tables
    assert len(tables["/truth"]) == expected["ticks"] // 20
    assert exo_log.metadata(compact_log_path)["log_profile"] == "compact"
