"""The console script says which extra is missing instead of a traceback."""

import subprocess
import sys


def test_missing_cli_extra_is_one_line_exit_2():
    code = (
        "import sys\n"
        "sys.modules['typer'] = None\n"  # as if the cli extra were not installed
        "from apfnav._entry import main\n"
        "sys.exit(main())\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.returncode == 2
    assert "pip install '.[cli]'" in p.stderr
    assert "Traceback" not in p.stderr and len(p.stderr.strip().splitlines()) == 1


def test_python_dash_m_apfnav_is_the_command():
    p = subprocess.run([sys.executable, "-m", "apfnav", "run", "no-such-scenario"],
                       capture_output=True, text=True)
    assert p.returncode == 2
    assert p.stderr.strip().splitlines() == [p.stderr.strip()]
    assert p.stderr.startswith("error: no-such-scenario: ")
