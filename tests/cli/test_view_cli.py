"""``apfnav view`` and the ``--html`` option of ``apfnav run`` and ``apfnav compare``."""

from __future__ import annotations

import builtins
import json
import re
import sys

import pytest

from apfnav.cli.main import main

pytest.importorskip("plotly", reason="the HTML view needs plotly (the view extra)")


def one_line_error(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


def _page(path) -> str:
    text = path.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>") and "plotly.js v" in text
    assert not re.search(r"<script[^>]+src=", text)
    return text


def test_view_writes_one_page_of_the_controllers(tmp_path, capsys):
    out = tmp_path / "sub" / "d.html"
    assert main(["view", "deadlock-2d", "--controllers", "potential,plain",
                 "--out", str(out)]) == 0
    cap = capsys.readouterr()
    assert f"wrote {out}" in cap.err and "potential" in cap.out and "plain" in cap.out
    text = _page(out)
    assert "potential method: vehicle" in text and "plain potential" in text
    assert "Not recorded" not in text  # the command records what the page shows
    assert out.stat().st_size < 10_000_000


def test_view_defaults_to_the_potential_controller_and_scenario_html(tmp_path, monkeypatch,
                                                                     capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["view", "deadlock-2d"]) == 0
    text = _page(tmp_path / "deadlock-2d.html")
    assert "potential method: vehicle" in text and "plain potential" not in text


def test_run_and_compare_write_html(tmp_path, capsys):
    page = tmp_path / "run.html"
    assert main(["run", "deadlock-2d", "--json", "--html", str(page)]) == 0
    cap = capsys.readouterr()
    json.loads(cap.out)  # stdout stays one JSON object; the note is on stderr
    assert f"wrote {page}" in cap.err
    _page(page)
    page = tmp_path / "compare.html"
    assert main(["compare", "deadlock-2d", "--html", str(page)]) == 0
    text = _page(page)
    assert "potential method: vehicle" in text and "plain potential" in text


def test_html_metrics_match_the_printed_ones(tmp_path, capsys):
    page = tmp_path / "r.html"
    assert main(["run", "deadlock-2d", "--json", "--html", str(page)]) == 0
    metrics = json.loads(capsys.readouterr().out)
    assert main(["run", "deadlock-2d", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == metrics  # recording changes nothing
    assert f"<td>{metrics['path_length_m']:.1f}</td>" in page.read_text()


@pytest.mark.parametrize("args, option", [
    (["view", "deadlock-2d", "--controllers", "potential,nope"], "--controllers"),
    (["view", "deadlock-2d", "--controllers", "plain,plain"], "--controllers"),
    (["view", "deadlock-2d", "--controllers", " , "], "--controllers"),
    (["view", "deadlock-2d", "--controllers", "sequential"], "--controllers"),
])
def test_view_usage_errors(args, option, capsys):
    assert main(args) == 2
    assert one_line_error(capsys).startswith(f"error: {option}: ")


def test_html_to_a_directory_is_an_error_before_any_simulation(tmp_path, capsys):
    assert main(["run", "deadlock-2d", "--html", str(tmp_path)]) == 2
    line = one_line_error(capsys)
    assert line.startswith("error: --html: ") and "directory" in line
    assert main(["view", "deadlock-2d", "--out", str(tmp_path)]) == 2
    assert one_line_error(capsys).startswith("error: --out: ")


def test_without_plotly_one_line_naming_the_extra(tmp_path, monkeypatch, capsys):
    real = builtins.__import__

    def no_plotly(name, *args, **kwargs):
        if name == "plotly" or name.startswith("plotly."):
            raise ImportError("No module named 'plotly'")
        return real(name, *args, **kwargs)

    for mod in [m for m in sys.modules if m == "plotly" or m.startswith("plotly.")]:
        monkeypatch.delitem(sys.modules, mod)
    monkeypatch.setattr(builtins, "__import__", no_plotly)
    for args in (["view", "deadlock-2d", "--out", str(tmp_path / "v.html")],
                 ["run", "deadlock-2d", "--html", str(tmp_path / "r.html")]):
        assert main(args) == 2
        line = one_line_error(capsys)
        assert 'pip install "apfnav[view]"' in line and line.startswith("error: ")
    assert not list(tmp_path.iterdir())  # nothing simulated, nothing written


def test_help_names_the_extra_and_the_options(capsys):
    assert main(["view", "--help"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert 'pip install "apfnav[view]"' in out and "--controllers" in out
    for cmd in ("run", "compare"):
        assert main([cmd, "--help"]) == 0
        assert "--html" in capsys.readouterr().out
