"""The studies: what the project measures with its agents on its tasks, each in its home here.

A study is one module, or a small sub-package where it is several concepts, with its settings
as data beside it (``settings.toml``: budgets, compared agents, CI's bars, tuned
hyper-parameters, keyed by task name; rl-baselines3-zoo keeps one hyper-parameter file per
algorithm for the same reason). It writes its results under ``results/``; the CLI
(``experiments.commands``) parses a command's arguments, calls the study and prints.

- :mod:`experiments.studies.compare`: every agent on every task over seeds, the comparison
  table, CI's check (``mpgrammar compare``);
- :mod:`experiments.studies.generalization`: each demonstration-based agent's language and
  success against the number of demonstrations (``mpgrammar generalization``), two agents
  paired, the README's tic-tac-toe v1 table and its model-guided success;
- :mod:`experiments.studies.twins`: PPO tuned in the physics-free twins (``mpgrammar
  twin-tune``; the tuned settings every PPO training takes by default) and the figure of every
  twin run.

Shared by the studies: :mod:`experiments.studies.settings` (reading a settings file),
:mod:`experiments.studies.jobs` (running a study's jobs in processes or on Ray) and
:class:`experiments.studies.errors.StudyError`.
"""
