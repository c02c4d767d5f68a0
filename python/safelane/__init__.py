"""Python side of the safelane toolkit: reading its result files and turning them into tables
and figures (``safelane.report``). Run by the ``safelane report`` subcommand with Debian's
/usr/bin/python3 (numpy, scipy, statsmodels, matplotlib)."""
