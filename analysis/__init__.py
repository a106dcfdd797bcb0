"""The analysis stage: experiments, tables and paper-style figures.

Modules: :mod:`~analysis.reproduce` (``heteroswarm reproduce``: every
experiment, the figures and ``report.md``), :mod:`~analysis.experiments`
(the paper's experiments and the claims they test) on
:mod:`~analysis.experiment` (what an experiment is), :mod:`~analysis.figures`
(matplotlib figures from tidy tables), :mod:`~analysis.plot` (``heteroswarm
plot``: the right figure for a run directory, runs table or trace),
:mod:`~analysis.sweep` (``heteroswarm sweep``), :mod:`~analysis.compare`
(the drone on/off comparison), :mod:`~analysis.stats` (paired statistics)
and :mod:`~analysis.demo` (``heteroswarm demo``).
"""
