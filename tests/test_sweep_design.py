"""Sweep designs (grid, random, Latin hypercube), run keys, the streamed batch.csv, and bad input of
every ``batch`` argument (exit 2, one line, nothing written)."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from scipy.stats import norm

from bulletrov.batch import Design, parse_vary, plan
from bulletrov.batch.table import RowStream, read_rows
from bulletrov.cli import main
from bulletrov.errors import ConfigError
from conftest import stderr_lines

RANGES = ["environment.current_ned.0=uniform(-0.2, 0.2)", "environment.current_ned.1=uniform(0, 0.1)",
          "initial.position_ned.2=normal(5, 0.5)"]


def values(runs, key: str) -> np.ndarray:
    """A key's values as the runs' override text says (what the scenario of each run gets)."""
    out = []
    for r in runs:
        text = next(o for o in r.overrides if o.startswith(key + "="))
        out.append(float(text.split("=", 1)[1]))
    return np.array(out)


def design(**kw) -> Design:
    return Design(tuple(parse_vary(v) for v in kw.pop("vary", RANGES)), **kw)


def test_a_latin_hypercube_puts_one_sample_in_each_stratum_of_each_range():
    runs = plan(design(samples=32, design="lhs", seed=11))
    assert len(runs) == 32
    for key, lo, hi in (("environment.current_ned.0", -0.2, 0.2), ("environment.current_ned.1", 0.0, 0.1)):
        x = values(runs, key)
        strata = np.floor((x - lo) / (hi - lo) * 32).astype(int)
        assert sorted(strata) == list(range(32)), key  # every 1/32 of the range holds exactly one sample
    u = norm.cdf(values(runs, "initial.position_ned.2"), loc=5, scale=0.5)  # a normal: strata of probability
    assert sorted(np.floor(u * 32).astype(int)) == list(range(32))


def test_samples_are_reproducible_by_seed_and_differ_between_seeds():
    for kind in ("lhs", "random"):
        a, b = plan(design(samples=32, design=kind, seed=3)), plan(design(samples=32, design=kind, seed=3))
        assert [r.overrides for r in a] == [r.overrides for r in b]
        c = plan(design(samples=32, design=kind, seed=4))
        assert values(a, "environment.current_ned.1").tolist() != values(c, "environment.current_ned.1").tolist()
    x = values(plan(design(samples=200, design="random", seed=0)), "environment.current_ned.0")
    assert x.min() >= -0.2 and x.max() <= 0.2 and x.std() > 0.1  # spread over the range
    # random sampling is not stratified: 32 independent draws leave some of the 32 strata empty
    r = values(plan(design(samples=32, design="random", seed=3)), "environment.current_ned.1")
    assert len(set(np.floor(r / 0.1 * 32).astype(int))) < 32


def test_grid_samples_and_seeds_combine_and_keys_are_stable():
    d = design(vary=["simulation.dt=[0.01, 0.02]", "environment.current_ned.1=uniform(0, 0.1)"], samples=3,
               seeds=(0, 1))
    runs = plan(d)
    assert len(runs) == d.size == 12 and [r.index for r in runs] == list(range(12))
    assert [r.values["simulation.dt"] for r in runs] == [0.01] * 6 + [0.02] * 6
    assert [r.seed for r in runs[:4]] == [0, 1, 0, 1]
    assert len({r.key for r in runs}) == 12  # one key per run ...
    assert [r.key for r in plan(d)] == [r.key for r in runs]  # ... the same every time
    assert runs[0].overrides[-1] == "simulation.seed=0"
    grid = plan(design(vary=["simulation.dt=[0.01, 0.02]"]))
    assert [r.overrides for r in grid] == [("simulation.dt=0.01",), ("simulation.dt=0.02",)]


def test_batch_csv_streams_rows_and_drops_a_line_cut_by_a_kill(tmp_path):
    path = tmp_path / "batch.csv"
    s = RowStream(path, ["run", "key", "x"])
    s.append({"run": 0, "key": "a", "x": 0.5})
    assert path.read_bytes() == b"run,key,x\r\n0,a,0.5\r\n"  # on disk at once, header once
    s.close()
    s = RowStream(path, ["run", "key", "x"])  # reopened (resume): no second header
    s.append({"run": 1, "key": "b", "x": None})
    s.close()
    with open(path, "a") as f:
        f.write("2,c,0.2")  # the writer was killed mid-line
    header, rows = read_rows(path)
    assert header == ["run", "key", "x"] and [r["key"] for r in rows] == ["a", "b"] and rows[1]["x"] == ""
    assert path.read_bytes().endswith(b"1,b,\r\n")


@pytest.mark.parametrize("text, words", [
    ("k=uniform(1, 0)", "a < b"), ("k=normal(0, -1)", "sigma > 0"), ("k=uniform(1)", "two finite numbers"),
    ("k=normal(x, 1)", "two finite numbers"), ("k=uniform(0, inf)", "two finite numbers"),
    ("=[1, 2]", "KEY=[v1"), ("k=3", "YAML list"), ("k=[]", "YAML list")])
def test_a_bad_vary_names_vary(text, words):
    with pytest.raises(ConfigError) as e:
        parse_vary(text)
    assert "--vary" in str(e.value) and words in str(e.value)


BAD = {  # arguments -> words of the one line on stderr
    "--samples 0": (["--vary", "environment.current_ned.1=uniform(0, 0.1)", "--samples", "0"], "--samples"),
    "--samples x": (["--vary", "environment.current_ned.1=uniform(0, 0.1)", "--samples", "x"], "--samples"),
    "a range, no --samples": (["--vary", "environment.current_ned.1=uniform(0, 0.1)"], "--samples N"),
    "--samples, no range": (["--vary", "simulation.dt=[0.01]", "--samples", "4"], "--samples needs"),
    "--design x": (["--vary", "environment.current_ned.1=uniform(0, 0.1)", "--samples", "4", "--design", "x"],
                   "--design"),
    "--design, no --samples": (["--design", "lhs"], "--design"),
    "--design-seed -1": (["--vary", "environment.current_ned.1=uniform(0, 0.1)", "--samples", "4",
                          "--design-seed", "-1"], "--design-seed"),
    "a bad range": (["--vary", "environment.current_ned.1=uniform(0.1, 0)", "--samples", "4"], "--vary"),
    "a bad key in a range": (["--vary", "environment.nope=uniform(0, 1)", "--samples", "4"], "environment.nope"),
    "a sample the scenario refuses": (["--vary", "simulation.dt=normal(0.01, 0.5)", "--samples", "8"],
                                      "simulation.dt"),
    "a key varied twice": (["--vary", "simulation.dt=[0.01]", "--vary", "simulation.dt=[0.02]"], "twice"),
    "--scheduler bad": (["--scheduler", "localhost"], "--scheduler: expected tcp://HOST:PORT"),
    "--scheduler bad port": (["--scheduler", "tcp://127.0.0.1:99999"], "--scheduler"),
    "--scheduler nobody": (["--scheduler", "tcp://127.0.0.1:{port}"], "no Dask scheduler answers"),
    "--scheduler and --jobs": (["--scheduler", "tcp://127.0.0.1:8786", "--jobs", "2"], "--jobs"),
    "--resume nothing": (["--resume"], "nothing to resume"),
    "--resume --overwrite": (["--resume", "--overwrite"], "--resume"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_batch_arguments_are_one_line_and_write_nothing(case, tmp_path, capsys):
    import socket

    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    args, words = BAD[case]
    out = tmp_path / "b"
    try:
        code = main(["batch", "dp_current", *[a.format(port=port) for a in args], "--out", str(out), "--no-progress"])
    except SystemExit as e:  # argparse's own checks
        code = e.code
    err = stderr_lines(capsys.readouterr().err)
    assert code == 2 and len(err) == 1 and words in err[0], (case, err)
    assert err[0].startswith("bulletrov: ") and not out.exists()


def test_resume_refuses_another_sweep_and_a_finished_one_runs_nothing(tmp_path, capsys):
    out = tmp_path / "b"
    base = ["batch", "dp_current", "--set", "simulation.duration=1", "--vary", "environment.current_ned.1=[0, 0.05]",
            "--out", str(out), "--no-progress", "--no-plots", "--jobs", "1"]
    assert main(base) == 0
    before = (out / "batch.csv").read_text()
    assert main([*base, "--resume"]) == 0  # complete: nothing left to run
    assert "(0 run now" in capsys.readouterr().out and (out / "batch.csv").read_text() == before
    other = [a.replace("0.05]", "0.07]") for a in base]
    assert main([*other, "--resume"]) == 2
    err = stderr_lines(capsys.readouterr().err)
    assert len(err) == 1 and "another sweep" in err[0] and (out / "batch.csv").read_text() == before
    rows = list(csv.DictReader(open(out / "batch.csv")))
    assert [r["environment.current_ned.1"] for r in rows] == ["0", "0.05"]
