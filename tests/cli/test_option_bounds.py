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
