"""Numeric command-line options out of range: ``error: --option: ...`` and exit 2."""

import pytest

from apfnav.cli.main import main


@pytest.mark.parametrize("argv, option", [
    (["run", "deadlock-2d", "--seed", str(2**64)], "--seed"),
    (["run", "deadlock-2d", "--seed", "-1"], "--seed"),
    (["run", "deadlock-2d", "--dpi", "nan"], "--dpi"),
    (["run", "deadlock-2d", "--dpi", "1e308"], "--dpi"),
    (["compare", "deadlock-2d", "--seed", "99999999999999999999999"], "--seed"),
    (["field", "deadlock-2d", "--seed", str(2**40)], "--seed"),
])
def test_out_of_range_option_exits_2_naming_it(argv, option, capsys, tmp_path,
                                                 monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {option}: "), err


_DESIGN = ["design", "--profile", "missing.toml", "--sensor"]
_IDENTIFY = ["identify", "--vehicle", "point", "--out", "ident"]


@pytest.mark.parametrize("argv, expected", [
    ([*_DESIGN, "omni", "--range", "1e-320"], "--range: expected a number in [1e-06, 100000] m, "
                                              "got 1e-320"),
    ([*_DESIGN, "paper", "--range", "1e-7"], "--range: expected a number in"),
    ([*_DESIGN, "fls", "--range", "nan"], "--range: expected a number in"),
    ([*_DESIGN, "lidar", "--range", "inf"], "--range: expected a number in"),
    ([*_DESIGN, "lidar", "--range", "1e308"], "--range: expected a number in"),
    ([*_DESIGN, "lidar", "--range", "-1"], "--range: expected a number in"),
    ([*_IDENTIFY, "--hull-radius", "nan"], "--hull-radius: expected a number in [1e-06, 100] m, "
                                           "got nan"),
    ([*_IDENTIFY, "--hull-radius", "1e-320"], "--hull-radius: expected a number in"),
    ([*_IDENTIFY, "--hull-radius", "0"], "--hull-radius: expected a number in"),
    ([*_IDENTIFY, "--hull-radius", "1e30"], "--hull-radius: expected a number in"),
    ([*_IDENTIFY, "--speed-range", "nan,1"], "--speed-range: expected 0 <= LOWEST <= HIGHEST "
                                             "<= 50 m/s"),
    ([*_IDENTIFY, "--speed-range", "0,inf"], "--speed-range: expected 0 <= LOWEST"),
    ([*_IDENTIFY, "--speed-range", "0,1e308"], "--speed-range: expected 0 <= LOWEST"),
    ([*_IDENTIFY, "--speed-range", "-1,1"], "--speed-range: expected 0 <= LOWEST"),
    ([*_IDENTIFY, "--speed-range", "2,1"], "--speed-range: expected 0 <= LOWEST"),
    ([*_IDENTIFY, "--speed-range", "0,0"], "--speed-range: expected 0 <= LOWEST"),
    ([*_IDENTIFY, "--speed-range", "1e-320,1"], "--speed-range: expected 0 <= LOWEST"),
    (["barn", "--worlds", "0", "--seeds", str(2**32)],
     f"--seeds: expected seeds in [0, {2**32 - 1}], got {2**32}"),
    (["barn", "--worlds", "0", "--seeds", f"0-{10**30}"], "--seeds: expected seeds in"),
    (["barn", "--worlds", "0", "--seeds", f"0-{2**32 - 1}"],
     "--seeds: expected at most 100000 seeds"),
    (["barn", "--worlds", "0", "--seeds", "0-99999,100000-100001"],
     "--seeds: expected at most 100000 seeds"),
    (["batch", "paper", "--workers", "1025"], "--workers: expected an integer in [0, 1024], "
                                              "got 1025"),
    (["batch", "paper", "--workers", str(10**30)], f"--workers: expected an integer in "
                                                   f"[0, 1024], got {10**30}"),
    (["batch", "paper", "--workers", "-1"], "--workers: expected an integer in [0, 1024]"),
    (["barn", "--worlds", "0", "--workers", str(10**30)], "--workers: expected an integer in"),
    (["barn-report", "missing.sqlite", "--workers", "100000"], "--workers: expected an integer"),
    (["barn-report", "missing.sqlite", "--workers", "-1"], "--workers: expected an integer"),
])
def test_out_of_range_option_names_the_range_and_the_value(argv, expected, capsys, tmp_path,
                                                            monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {expected}"), err
    assert ", got " in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # failed before any output
