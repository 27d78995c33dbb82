"""The graph world model (residual dynamics, locality mask, violation heads).

Depends on fold_env (never the reverse). Not implemented yet: see the issue tracker.
"""
