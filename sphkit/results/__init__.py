"""Reading what was run: verdicts over seeds, the Pareto front, convergence orders,
the report and the Python API.
"""
