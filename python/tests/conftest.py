"""The logs under test are written by the Rust test that runs this suite
(crates/log/tests/python_package.rs): EXO_TEST_LOG (full profile) and EXO_TEST_LOG_COMPACT,
with EXO_TEST_EXPECTED, a JSON file of frames as the writer had them."""

import json
import os

import pytest


def _env(name):
    value = os.environ.get(name)
    if not value:
        pytest.fail(f"{name} is not set: run this suite through `cargo test -p exo-log`")
    return value


@pytest.fixture(scope="session")
def log_path():
    return _env("EXO_TEST_LOG")


@pytest.fixture(scope="session")
def compact_log_path():
    return _env("EXO_TEST_LOG_COMPACT")


@pytest.fixture(scope="session")
def expected():
    with open(_env("EXO_TEST_EXPECTED")) as f:
        return json.load(f)
