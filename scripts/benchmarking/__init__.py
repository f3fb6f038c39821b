"""The parts of ``tailsitter-benchmark``, in dataflow order.

conditions (sweeps), policies (who flies what), episodes (one batch of K), statistics, report
(Markdown, CSV), plots, backends (local, Ray); the command line is ``scripts/benchmark.py``.
"""
