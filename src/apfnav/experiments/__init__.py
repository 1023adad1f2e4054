"""Experiments on top of the simulator: suites, batch runs, BARN, the paper's reproduction."""
