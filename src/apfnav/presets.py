"""The named controller parameter sets: :mod:`apfnav.control.presets`, re-exported."""

from apfnav.control.presets import (
    DESIGNED_FROM,
    PRESETS,
    REMOVED,
    check_preset,
    preset,
    preset_config,
    split_preset,
)

__all__ = ["DESIGNED_FROM", "PRESETS", "REMOVED", "check_preset", "preset", "preset_config",
           "split_preset"]
