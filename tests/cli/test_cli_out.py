"""A reused ``--out`` directory: a command replaces only the files it writes, deletes
nothing, lists this run's files in ``apfnav-manifest.json`` and says which files of an
earlier run it did not rewrite."""

from __future__ import annotations

import json
from types import SimpleNamespace

import pytest

from apfnav.cli.main import main
from apfnav.io import MANIFEST, leftover_files, read_manifest, write_manifest

RUN_FILES = ["metrics.json", "path.png", "trajectory.csv", "trajectory.parquet"]
COMPARE_FILES = ["compare.png", "time.png", "energy.png", "compare.csv"]


def manifest(out) -> dict:
    return json.loads((out / MANIFEST).read_text())


# --------------------------------------------------------------------------- io helpers


def test_manifest_round_trip_and_leftovers(tmp_path):
    out = tmp_path / "o"
    (out / "gallery").mkdir(parents=True)
    for name in ("a.png", "b.png", "mine.txt", ".hidden", "gallery/x.png", "gallery/y.png"):
        (out / name).write_text(name)
    path = write_manifest(out, [out / "a.png", out / "gallery" / "x.png"], command="apfnav t",
                          options={"seed": 1})
    assert path == out / MANIFEST
    data = manifest(out)
    assert data["files"] == ["a.png", "gallery/x.png"]
    assert data["command"] == "apfnav t" and data["options"] == {"seed": 1}
    assert read_manifest(out) == ["a.png", "gallery/x.png"]
    # the next run writes only a.png: gallery/x.png is stale, the rest merely untouched
    stale, others = leftover_files(out, [out / "a.png"], read_manifest(out))
    assert stale == ["gallery/x.png"]
    assert others == ["b.png", "mine.txt"]  # only the directories this run wrote into
    assert not list(out.glob(".*.part"))


@pytest.mark.parametrize("text", ["not json", '{"files": 3}', '["a"]', ""])
def test_a_damaged_manifest_is_not_an_error(tmp_path, text):
    (tmp_path / MANIFEST).write_text(text)
    assert read_manifest(tmp_path) == []


# --------------------------------------------------------------------------- commands


def test_run_writes_a_manifest_of_its_files(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "deadlock-2d", "--out", str(out), "--dpi", "40", "--json"]) == 0
    cap = capsys.readouterr()
    json.loads(cap.out)  # stdout stays one JSON object
    data = manifest(out)
    assert sorted(data["files"]) == RUN_FILES
    assert data["command"] == "apfnav run" and data["options"]["scenario"] == "deadlock-2d"
    assert f"wrote {out / MANIFEST}" in cap.err
    assert "warning" not in cap.err and "note" not in cap.err  # a fresh directory


def test_reused_out_keeps_every_file_and_names_the_earlier_runs(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["run", "deadlock-2d", "--out", str(out), "--dpi", "40"]) == 0
    (out / "notes.txt").write_text("mine")
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.name != MANIFEST}
    capsys.readouterr()
    assert main(["compare", "deadlock-2d", "--out", str(out), "--dpi", "40"]) == 0
    err = capsys.readouterr().err
    # nothing deleted, nothing of the earlier run or the user's changed
    for name, content in before.items():
        assert (out / name).read_bytes() == content, name
    assert sorted(manifest(out)["files"]) == sorted(COMPARE_FILES)
    (warning,) = [ln for ln in err.splitlines() if ln.startswith("warning: ")]
    assert warning.startswith(f"warning: --out: {out}: 4 file(s) of an earlier run were not "
                              "rewritten")
    for name in RUN_FILES:
        assert name in warning
    assert "1 other file(s) there untouched" in warning and MANIFEST in warning


def test_rerun_into_the_same_out_is_quiet(tmp_path, capsys):
    out = tmp_path / "o"
    for _ in range(2):
        assert main(["compare", "deadlock-2d", "--out", str(out), "--dpi", "40"]) == 0
    err = capsys.readouterr().err
    assert "warning" not in err and "note:" not in err


def test_a_directory_from_before_manifests_gets_a_note(tmp_path, capsys):
    out = tmp_path / "o"
    out.mkdir()
    (out / "old-figure.png").write_text("old")
    assert main(["compare", "deadlock-2d", "--out", str(out), "--dpi", "40"]) == 0
    err = capsys.readouterr().err
    assert f"note: --out: {out}: 1 file(s) there were not written by this run" in err
    assert (out / "old-figure.png").read_text() == "old"


def _spec(suite, scenario, controller):
    return SimpleNamespace(
        suite=suite, scenario=SimpleNamespace(name=scenario, dimension=2),
        scenario_name=scenario, scenario_hash=f"h-{scenario}", controller=controller,
        label=controller, config_hash=f"c-{controller}", overrides_table={}, seed=0,
        straight_m=10.0, key=(suite, f"h-{scenario}", controller, f"c-{controller}", 0),
    )


def _results(path, suites):
    from apfnav.experiments.batch.store import ResultStore

    metrics = {"success": True, "collided": False, "time_s": 10.0, "path_length_m": 11.0,
               "energy_index": 1.0, "min_clearance_m": 0.5, "escapes": None}
    with ResultStore(path) as store:
        for suite in suites:
            for ctrl in ("plain", "potential"):
                store.add_run(_spec(suite, "w0", ctrl), "arrived", metrics, 1.0)
    return path


def test_report_into_a_used_out_flags_the_figures_of_a_suite_no_longer_there(tmp_path,
                                                                          capsys):
    pytest.importorskip("matplotlib")
    out = tmp_path / "report"
    assert main(["report", str(_results(tmp_path / "a.sqlite", ["s", "t"])),
                 "--out", str(out)]) == 0
    assert (out / "t-time.png").exists()
    capsys.readouterr()
    assert main(["report", str(_results(tmp_path / "b.sqlite", ["s"])), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    (warning,) = [ln for ln in err.splitlines() if ln.startswith("warning: ")]
    for name in ("t-time.png", "t-energy.png", "t-success.png"):
        assert name in warning
        assert (out / name).exists()  # kept: apfnav never deletes
    files = manifest(out)["files"]
    assert "s-time.png" in files and "t-time.png" not in files
    assert "listed in apfnav-manifest.json" in err
