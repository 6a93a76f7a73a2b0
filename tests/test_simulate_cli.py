"""``pmsm-fcs simulate`` for one's own drive: a motor file, profiles on the command line or
from CSV, every controller option, metrics without ``--out``, figures, and outputs by
extension (.npz, .csv that plain ``pandas.read_csv`` reads, with a JSON sidecar, .mat), each
at exactly the path given; and the Results API behind them (plot, to_dataframe,
SimConfig.from_dict of a saved run)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import scipy.io

import pmsm_fcs as pf
from pmsm_fcs import cli
from pmsm_fcs import simulation as sim
from pmsm_fcs.experiments import scenarios

ROOT = Path(__file__).resolve().parent.parent
SERVO = ROOT / "examples" / "motors" / "servo_2p2nm.toml"
DRIVE = ["--motor", str(SERVO), "--speed", "0:1000,0.04:-500", "--load", "0:0,0.02:1.0",
         "--t-end", "0.06"]  # fmt: skip


def installed_command() -> str:
    """The ``pmsm-fcs`` console script of the environment running the tests."""
    here = Path(sys.executable).parent / "pmsm-fcs"
    found = str(here) if here.exists() else shutil.which("pmsm-fcs")
    assert found, "the pmsm-fcs command is not installed (pip install -e .)"
    return found


def test_the_installed_command_writes_a_csv_pandas_reads_and_an_svg(tmp_path):
    env = dict(os.environ, MPLBACKEND="")  # the command must not need a backend chosen
    env.pop("MPLBACKEND")
    cmd = [installed_command(), "simulate", "--motor", str(SERVO), "--speed",
           "0:1000,0.05:-1000", "--load", "0:0,0.03:1.5", "--strategy", "im", "--horizon",
           "2", "--out", "run.csv", "--plot", "run.svg"]  # fmt: skip
    done = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "wrote run.csv, run.json, run.svg" in done.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv", "run.json", "run.svg"]
    frame = pd.read_csv(tmp_path / "run.csv")  # no options
    assert list(frame.columns) == [sim.results.column_name(n) for n in sim.RESULT_FIELDS]
    assert {"t [s]", "i_d [A]", "i_q [A]", "w_m [rad/s]", "T_e [N m]", "u_alpha [V]",
            "u_beta [V]"} <= set(frame.columns)  # fmt: skip
    assert all(frame[c].dtype.kind in "fi" for c in frame.columns)
    assert len(frame) == round(0.15 / 30e-6)  # 0.1 s after the last change
    # The sidecar rebuilds the run, which gives the same numbers as the CSV.
    meta = json.loads((tmp_path / "run.json").read_text())
    cfg = sim.SimConfig.from_dict(meta)
    assert cfg.motor == pf.MotorParams.from_file(SERVO) and cfg.strategy == "im"
    again = sim.run(cfg).to_dataframe()
    pd.testing.assert_frame_equal(frame, again, check_dtype=False, rtol=0, atol=0)
    # The speed reference was reached both ways, in rpm on the command line.
    rpm = sim.rad_s_to_rpm(frame["w_m [rad/s]"].to_numpy())
    # (the 20 Hz PI overshoots the first step by about 5 %)
    assert abs(rpm[int(0.029 / 30e-6)] - 1000) < 60 and abs(rpm[-1] + 1000) < 30
    svg = (tmp_path / "run.svg").read_text()
    assert svg.startswith("<?xml") and "<svg" in svg and "speed [rpm]" in svg


def run_cli(args, capsys):
    code = cli.main(["simulate", *args])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_metrics_are_printed_without_out(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run_cli(DRIVE, capsys)
    assert code == 0, err
    assert "servo_2p2nm" in out and "switching frequency" in out and "kHz" in out
    assert "speed -" in out and "rpm" in out and "T_e" in out
    assert "wrote" not in out and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("suffix", [".npz", ".csv", ".mat"])
def test_outputs_by_extension_at_the_path_given(suffix, tmp_path, capsys):
    path = tmp_path / f"my run{suffix}"
    code, out, err = run_cli([*DRIVE, "--out", str(path)], capsys)
    assert code == 0, err
    names = sorted(p.name for p in tmp_path.iterdir())
    want = sorted([path.name] + (["my run.json"] if suffix == ".csv" else []))
    assert names == want  # exactly the path given; nothing else, no temporary left
    cfg = sim.SimConfig.from_dict(_metadata(path))
    r = sim.run(cfg)
    if suffix == ".npz":
        back = sim.Results.load_npz(path)
    elif suffix == ".csv":
        back = sim.Results.load_csv(path)
    else:
        mat = scipy.io.loadmat(path)
        assert mat["i_q"].shape == (len(r), 1)  # column vectors
        back = r  # compared below array by array
        for name in sim.RESULT_FIELDS:
            np.testing.assert_array_equal(mat[name][:, 0], getattr(r, name), err_msg=name)
    for name in sim.RESULT_FIELDS:
        np.testing.assert_array_equal(getattr(back, name), getattr(r, name), err_msg=name)


def _metadata(path: Path) -> dict:
    if path.suffix == ".npz":
        return sim.Results.load_npz(path).metadata
    if path.suffix == ".csv":
        return json.loads(path.with_suffix(".json").read_text())
    return json.loads(str(scipy.io.loadmat(path)["metadata"][0]))


@pytest.mark.parametrize("suffix", [".png", ".pdf"])
def test_plots_by_extension(suffix, tmp_path, capsys):
    path = tmp_path / f"fig{suffix}"
    code, _, err = run_cli([*DRIVE, "--plot", str(path)], capsys)
    assert code == 0, err
    magic = {".png": b"\x89PNG", ".pdf": b"%PDF"}[suffix]
    assert path.read_bytes().startswith(magic)


def test_bad_paths_are_refused_before_the_run(tmp_path, capsys):
    for option, name in (("--out", "run.txt"), ("--plot", "fig.jpg"), ("--out", "")):
        code, _, err = run_cli([*DRIVE, option, str(tmp_path / name) if name else ""], capsys)
        assert code == 2 and option in err, err
    (tmp_path / "run.json").mkdir()  # the CSV's sidecar cannot be written
    code, _, err = run_cli([*DRIVE, "--out", str(tmp_path / "run.csv")], capsys)
    assert code == 2 and "metadata" in err and "directory" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.json"]


def test_every_option_reaches_the_configuration(tmp_path, capsys):
    path = tmp_path / "r.npz"
    args = [*DRIVE, "--strategy", "sphere", "--horizon", "2", "--cost", "l2", "--lambda-sw",
            "0.1", "--angle-offset", "0.5", "--node-budget", "500", "--beam-width", "3",
            "--relaxed-bound", "--id-ref", "mtpa", "--iq-limit", "4.5", "--dead-time", "1e-6",
            "--alpha", "100", "--ts", "50e-6", "--out", str(path)]  # fmt: skip
    code, out, err = run_cli(args, capsys)
    assert code == 0, err
    meta = sim.Results.load_npz(path).metadata
    want = dict(strategy="sphere", horizon=2, cost="l2", lambda_sw=0.1, angle_offset=0.5,
                node_budget=500, beam_width=3, relaxed_bound=True, i_d_ref="mtpa",
                i_q_limit=4.5, dead_time=1e-6, alpha=100.0, ts=50e-6)  # fmt: skip
    assert {k: meta[k] for k in want} == want
    assert "iq* limit 4.500 A" in out and "dead time 1 us" in out


def test_profiles_from_csv_files(tmp_path, capsys):
    (tmp_path / "speed.csv").write_text("t,rpm\n0,500\n0.02,800\n")
    (tmp_path / "load.csv").write_text("0.0,0.0\n0.01,0.5\n")
    out = tmp_path / "r.npz"
    args = ["--motor", str(SERVO), "--speed-csv", str(tmp_path / "speed.csv"), "--load-csv",
            str(tmp_path / "load.csv"), "--out", str(out)]  # fmt: skip
    code, _, err = run_cli(args, capsys)
    assert code == 0, err
    r = sim.Results.load_npz(out)
    assert r.t[-1] == pytest.approx(0.12 - 30e-6)  # 0.1 s after the last change
    at = np.searchsorted(r.t, [0.0, 0.0199, 0.0201, 0.0099, 0.0101])
    np.testing.assert_allclose(sim.rad_s_to_rpm(r.w_ref[at[:3]]), [500, 500, 800])
    np.testing.assert_array_equal(r.T_L[at[3:]], [0.0, 0.5])
    (tmp_path / "bad.csv").write_text("0,1\n0.1,x\n")
    code, _, err = run_cli(["--speed-csv", str(tmp_path / "bad.csv")], capsys)
    assert code == 2 and "bad.csv line 2" in err


@pytest.mark.parametrize(
    "args, message",
    [
        (["--speed", "0-1000"], "T:VALUE"),
        (["--speed", "0:1000,0:500"], "strictly increasing"),
        (["--speed", "0:1e9"], "expected -100000 to 100000"),
        (["--load", "0:nan"], "expected"),
        (["--scenario", "steady", "--speed", "0:100"], "not allowed together"),
        (["--speed", "0:1", "--speed-csv", "x.csv"], "not allowed together"),
        (["--eso", "--speed-loop", "pi"], "not allowed together"),
        (["--motor", "no/such/motor.toml"], "no such file"),
        (["--id-ref", "max"], "--id-ref"),
        (["--dead-time", "-1e-6"], "--dead-time"),
        (["--dead-time", "40e-6"], "dead_time"),  # not below ts
        (["--strategy", "fuzzy"], "invalid choice"),
        (["--cost", "l3"], "invalid choice"),
    ],
)
def test_bad_command_lines_are_refused_by_name(args, message, capsys):
    with pytest.raises(SystemExit) as exc:
        raise SystemExit(cli.main(["simulate", *args]))
    assert exc.value.code == 2
    assert message in capsys.readouterr().err


def test_help_lists_the_scenarios_one_line_each(capsys):
    with pytest.raises(SystemExit):
        cli.main(["simulate", "--help"])
    text = capsys.readouterr().out
    lines = text[text.index("scenarios (--scenario NAME):") :].splitlines()[1:]
    assert [line.split()[0] for line in lines] == list(scenarios.names())
    width = max(map(len, scenarios.names()))
    for name, line in zip(scenarios.names(), lines):
        assert line == f"  {name:<{width}}  {scenarios.get(name).description}"


def test_a_scenario_runs_with_the_drive_options(tmp_path, capsys):
    path = tmp_path / "s.npz"
    args = ["--scenario", "steady", "--quick", "--t-end", "0.05", "--dead-time", "1e-6",
            "--out", str(path)]  # fmt: skip
    code, out, err = run_cli(args, capsys)
    assert code == 0, err
    assert out.startswith("steady: ")
    meta = sim.Results.load_npz(path).metadata
    # The command line's default limit, unless --iq-limit says otherwise.
    assert meta["i_q_limit"] is None and meta["dead_time"] == 1e-6


def test_results_plot_and_dataframe(monkeypatch):
    r = sim.run(sim.SimConfig(pf.MotorParams.paper(), w_ref=100.0, t_end=0.01, label="x"))
    from matplotlib.figure import Figure

    fig = r.plot()
    assert isinstance(fig, Figure) and len(fig.axes) == 4
    assert fig.axes[0].get_ylabel() == "speed [rpm]"
    frame = r.to_dataframe()
    assert frame.shape == (len(r), len(sim.RESULT_FIELDS))
    np.testing.assert_array_equal(frame["i_q [A]"], r.i_q)
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ImportError, match="pip install pandas"):
        r.to_dataframe()
    monkeypatch.setitem(sys.modules, "scipy", None)
    monkeypatch.setitem(sys.modules, "scipy.io", None)
    with pytest.raises(ImportError, match="pip install scipy"):
        r.save_mat("never.mat")
    assert not Path("never.mat").exists()
