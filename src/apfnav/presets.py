"""The named controller parameter sets: :mod:`apfnav.control.presets`, re-exported."""

from apfnav.control.presets import PRESETS, expand, preset, preset_config, preset_difference

__all__ = ["PRESETS", "expand", "preset", "preset_config", "preset_difference"]
