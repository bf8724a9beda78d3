"""The comparison study (``mpgrammar compare``): every agent on every task over seeds.

``grid`` builds and runs the jobs, ``report`` writes the tables and plots, ``check`` is CI's check
of the table, ``settings`` reads the study's budgets, agents and bars (``settings.toml``).
"""
