"""The notebooks' measurements: error budgets, oracles, sweeps and leave-one-out comparisons.

Not API: these modules may change whenever a notebook's question changes; the library never imports
them.
"""
