"""The twin studies: PPO tuned in the physics-free twins (``tuning``, ``mpgrammar twin-tune``,
and the tuned settings every PPO training takes, ``settings.toml``) and the figure of every
``twin-train`` run (``curves``)."""
