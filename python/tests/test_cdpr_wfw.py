"""The Python package against the command line: the same numbers, the same messages."""

import os
import subprocess
import tomllib
from pathlib import Path

import numpy as np
import pytest

import cdpr_wfw

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "configs" / "paper.toml"
MINIMAL = ROOT / "configs" / "minimal.toml"


def cli(*args):
    """Runs the command line (built by `cargo build --release` at the root)."""
    exe = os.environ.get("CDPR_WFW_BIN", str(ROOT / "target" / "release" / "cdpr-wfw"))
    return subprocess.run([exe, *map(str, args)], capture_output=True, text=True)


def read_csv(path):
    m = cdpr_wfw._parse_csv(Path(path).read_text())
    return m


def test_analyze_equals_the_command_line_csv(tmp_path):
    out = tmp_path / "wfw.csv"
    r = cli("analyze", PAPER, "--columns", "margin", "-o", out)
    assert r.returncode == 0, r.stderr
    expected = read_csv(out)
    m = cdpr_wfw.analyze(PAPER, columns=["margin"])
    assert m.columns == list(expected.keys())
    for name, column in expected.items():
        if column.dtype == float:
            np.testing.assert_array_equal(m[name], column, err_msg=name)
        else:
            assert list(m[name]) == list(column), name
    assert m.summary["points"] == 343
    assert int(m["feasible"].sum()) == m.summary["feasible"]
    # The margin is positive exactly at feasible points.
    assert np.all((m["margin"] > 0) == m["feasible"])


def test_a_config_error_is_a_value_error_with_file_and_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(MINIMAL.read_text().replace("tension_max = 1000.0", "tension_max = -5.0"))
    r = cli("analyze", bad, "-o", tmp_path / "x.csv")
    assert r.returncode == 2
    with pytest.raises(ValueError) as e:
        cdpr_wfw.analyze(bad)
    message = str(e.value)
    assert f"{bad}:" in message and "cable.tension_max" in message
    # The same problem lines as the command line prints.
    for line in r.stderr.splitlines()[1:]:
        assert line.strip() in message


def test_a_dict_config_equals_its_toml():
    d = tomllib.loads(MINIMAL.read_text())
    from_dict = cdpr_wfw.analyze(cdpr_wfw.Config.from_dict(d))
    from_file = cdpr_wfw.analyze(MINIMAL)
    for name in from_file:
        if from_file[name].dtype == float:
            np.testing.assert_array_equal(from_dict[name], from_file[name], err_msg=name)
        else:
            assert list(from_dict[name]) == list(from_file[name]), name


def test_a_dict_config_error_names_the_key():
    d = tomllib.loads(MINIMAL.read_text())
    del d["platform"]["mass"]
    d["grid"]["step"] = -0.1
    with pytest.raises(ValueError) as e:
        cdpr_wfw.Config.from_dict(d)
    assert "<dict>" in str(e.value)
    assert "mass" in str(e.value)


def test_sweeping_a_parameter_moves_the_workspace_as_the_command_line_does():
    feasible = []
    for t_max in (500.0, 1000.0, 4000.0):
        m = cdpr_wfw.analyze(PAPER, set={"cable.tension_max": t_max}, accel=[100, 0, 0])
        r = cli("analyze", PAPER, "--set", f"cable.tension_max={t_max}", "--accel", "100,0,0", "-o", "-")
        assert r.returncode == 0, r.stderr
        assert int(m["feasible"].sum()) == sum(
            1 for line in r.stdout.splitlines() if ",true," in line
        )
        feasible.append(int(m["feasible"].sum()))
    assert feasible == sorted(feasible), "a stronger cable never shrinks the workspace"


def test_pose_is_the_command_line_json():
    import json

    r = cli("pose", PAPER, "--at", "0.1,0,0.4", "--json")
    assert r.returncode == 0, r.stderr
    assert cdpr_wfw.pose(PAPER, at=[0.1, 0, 0.4]) == json.loads(r.stdout)


def test_to_pandas_where_installed():
    pd = pytest.importorskip("pandas")
    df = cdpr_wfw.analyze(MINIMAL).to_pandas()
    assert isinstance(df, pd.DataFrame) and len(df) == 343


def test_unknown_column_group_is_refused():
    with pytest.raises(ValueError, match="unknown group"):
        cdpr_wfw.analyze(MINIMAL, columns=["margins"])


def test_trajectory_equals_the_command_line_csv(tmp_path):
    helix = ROOT / "examples" / "trajectory" / "helix.csv"
    out = tmp_path / "t.csv"
    r = cli("trajectory", PAPER, helix, "-o", out, "--distribution", "min_max")
    assert r.returncode == 0, r.stderr
    expected = read_csv(out)
    t = cdpr_wfw.trajectory(PAPER, helix, distribution="min_max")
    assert t.columns == list(expected.keys())
    for name, column in expected.items():
        if column.dtype == float:
            np.testing.assert_array_equal(t[name], column, err_msg=name)
        else:
            assert list(t[name]) == list(column), name
    with pytest.raises(ValueError, match="unknown method"):
        cdpr_wfw.trajectory(PAPER, helix, distribution="fastest")
