"""Agents for Origami-v0: the LM proposer, the MPC planner, baselines and evaluation.

Depends on fold_env (never the reverse). Not implemented yet: see the issue tracker.
"""
