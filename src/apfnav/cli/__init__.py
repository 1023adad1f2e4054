"""The `apfnav` command line."""
