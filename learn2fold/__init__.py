"""The ``learn2fold`` command line: one entry point over fold_env, world_model and agents.

It lives in its own package so that ``fold_env`` never imports the layers built on it.
"""

__all__: list[str] = []
