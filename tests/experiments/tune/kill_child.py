"""Run a tiny study and SIGKILL this process at the start of the N-th chunk evaluation.

``python kill_child.py SUITE SPACE STUDY TRIALS KILL_AT TPE_STARTUP`` (a helper of
``test_resume.py``, not a test)."""

import os
import signal
import sys

from apfnav.experiments.tune import study as st
from apfnav.experiments.tune.run import tune


def main() -> None:
    suite, space, db, trials, kill_at, startup = sys.argv[1:7]
    st.TPE_STARTUP = int(startup)
    calls = [0]
    original = st.Evaluator.scores

    def scores(self, worlds, overrides):
        calls[0] += 1
        if calls[0] == int(kill_at):
            os.kill(os.getpid(), signal.SIGKILL)
        return original(self, worlds, overrides)

    st.Evaluator.scores = scores
    tune(suite, trials=int(trials), study=db, space=space, workers=0, chunks=3,
         evaluate_held_out=False)


if __name__ == "__main__":
    main()
