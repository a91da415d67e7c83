"""The Ray sweep driver's command line (``python -m exo_log.sweep``), without Ray: the grid
arguments reach ``exo sweep`` as they were given, and a missing binary is a clear error. The
driver against ``exo sweep`` itself, on Ray, is crates/cli/tests/ray_sweep.rs."""

import os
import stat

import pytest

from exo_log.sweep import cli
from exo_log.sweep.binary import NoExoBinary, find_exo


def test_the_grid_arguments_reach_exo_sweep_in_its_syntax():
    argv = ["knee-swing", "--param", "a.b=0:1:3", "--param", "c[2]=-1:1:2", "--seeds", "4",
            "--seed0", "7", "--duration", "1.5", "--set", "x.y=2", "--peer-timeout-ms", "900",
            "--out", "d", "--jobs", "3", "--address", "auto", "--exo", "/bin/true"]
    ns = cli.parser().parse_args(argv)
    assert cli.grid_args(ns) == [
        "knee-swing", "--param", "a.b=0:1:3", "--param", "c[2]=-1:1:2", "--seeds", "4",
        "--seed0", "7", "--duration", "1.5", "--set", "x.y=2", "--peer-timeout-ms", "900"]
    # Left out, an option is exo sweep's default, not the driver's.
    ns = cli.parser().parse_args(["walk", "--param", "a=0:1:2", "--out", "d"])
    assert cli.grid_args(ns) == ["walk", "--param", "a=0:1:2"]


def test_a_bad_command_line_is_a_usage_error(capsys):
    for argv in (["walk", "--out", "d"],  # no --param
                 ["walk", "--param", "a=0:1:2", "--out", "d", "--address", "auto",
                  "--num-cpus", "2"],
                 ["walk", "--param", "a=0:1:2", "--out", "d", "--jobs", "0"]):
        with pytest.raises(SystemExit) as e:
            cli.main(argv)
        assert e.value.code == 2, argv
    assert "--num-cpus" in capsys.readouterr().err


def test_a_binary_that_cannot_run_is_named(tmp_path, capsys):
    plain = tmp_path / "exo"
    plain.write_text("not a program")
    with pytest.raises(NoExoBinary, match="not an executable file"):
        find_exo(str(plain))
    assert cli.main(["walk", "--param", "a=0:1:2", "--out", str(tmp_path / "d"),
                     "--exo", str(tmp_path / "missing")]) == 3
    assert "--exo" in capsys.readouterr().err
    plain.chmod(plain.stat().st_mode | stat.S_IXUSR)
    assert find_exo(str(plain)) == os.path.realpath(plain)
