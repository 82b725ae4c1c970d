"""Layer 10, one module per figure: saved arrays -> PNG + PDF; never computes a graph, a
potential or a metric.

May import: ``core`` and ``plots`` itself; never ``experiments``.
"""
