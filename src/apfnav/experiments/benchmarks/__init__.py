"""External benchmarks: the BARN worlds (:mod:`apfnav.experiments.benchmarks.barn`), their batch
command (:mod:`apfnav.cli.barn`), report (:mod:`apfnav.experiments.benchmarks.barn_report`) and
failure gallery (:mod:`apfnav.experiments.benchmarks.gallery`). See ``docs/barn.md``."""
