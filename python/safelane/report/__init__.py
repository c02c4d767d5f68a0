"""Paper-ready reports of safelane result files (docs/closed-loop.md, "Statistics").

- ``stats``: bootstrap intervals, binomial intervals, paired comparisons, Holm correction;
- ``results``: reading result files and refusing to combine incompatible runs;
- ``metrics``: names, units and directions of the closed-loop metrics;
- ``tables``: Markdown and LaTeX (booktabs) tables;
- ``figures``: PDF, SVG and PNG figures at one- and two-column widths;
- ``__main__``: the command line that ``safelane report`` runs.
"""
