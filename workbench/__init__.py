"""WMR control workbench: trajectory-tracking controllers for differential-drive robots.

Layers (imports only go downwards): errors → files (TOML, validation) → robot, trajectory,
tracking, fuzzy, mpc model → controllers → simulate/results → metrics/report → cli.
"""

from workbench._version import __version__  # the one definition: workbench/_version.py
