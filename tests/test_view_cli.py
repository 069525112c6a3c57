"""``bulletrov view`` and ``--view`` on bad input and without viser: one line, exit 2, nothing served;
who can connect (loopback or not)."""

import sys

import pytest

from bulletrov.cli import main
from bulletrov.view.command import is_loopback, warn_host


def test_without_viser_the_view_says_how_to_install_it(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "viser", None)  # import viser -> ImportError
    assert main(["view", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["bulletrov: the view needs viser: pip install 'bulletrov[view]'"]
    assert main(["run", "demo", "--view", "--out", str(tmp_path / "o")]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        "bulletrov: command line: --view: the view needs viser: pip install 'bulletrov[view]'"]
    assert not (tmp_path / "o").exists()


def test_a_folder_that_is_not_a_run_is_one_line(tmp_path, capsys):
    pytest.importorskip("viser")
    assert main(["view", str(tmp_path), "--port", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "scenario.resolved.yaml" in err[0] and str(tmp_path) in err[0]


@pytest.mark.parametrize("port", ["-1", "65536", "http"])
def test_a_bad_port_is_one_line(tmp_path, capsys, port):
    with pytest.raises(SystemExit) as e:
        main(["view", str(tmp_path), "--port", port])
    assert e.value.code == 2
    assert capsys.readouterr().err.startswith("bulletrov: command line: --port: ")


def test_only_loopback_is_private(capsys):
    assert all(is_loopback(h) for h in ("127.0.0.1", "127.5.0.1", "::1", "localhost"))
    assert not any(is_loopback(h) for h in ("0.0.0.0", "::", "192.168.1.4", "example.org"))
    warn_host("127.0.0.1", 8080)
    assert capsys.readouterr().err == ""
    warn_host("0.0.0.0", 8080)
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "0.0.0.0:8080" in lines[0] and "can now connect" in lines[0]
