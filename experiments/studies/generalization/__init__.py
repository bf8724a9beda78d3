"""The generalisation study (``mpgrammar generalization``): each demonstration-based agent's
language and success against the number of demonstrations.

``grid`` builds and runs the jobs, ``report`` writes the table, summary and plot, ``pair`` sets
two agents side by side, ``v1_table`` is the README's tic-tac-toe v1 table and
``v1_situations`` its model-guided success; ``settings`` reads ``settings.toml``.
"""
