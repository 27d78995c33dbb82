# Learn2Fold MPC planner (agents/mpc.py, paper §3.4). Tuned on val only
# (learn2fold eval --method full --split val --per-category 2 --runs 1 --mpc KEY=VALUE ...;
# the runs and their figures: docs/design/mpc.md).
k: 8                # candidates per round (nucleus samples, duplicates merged)
temperature: 1.0
top_p: 0.95
lambda_goal: 4.0    # weight of U_goal, the goal distance after the step
lambda_cst: 0.5     # weight of log(eps + 1 - max violation), violation = P(invalid) P(e | invalid)
lambda_stop: 4.0    # stop ends the episode: it pays lambda_stop * U_goal more
epsilon: 0.05
tau: -8.0           # re-sample when the best score is under this
top_m: 3            # edges banned per re-sampling round (highest predicted violation)
max_resample: 3
resample_temperature: 0.3   # each re-sampling round this much warmer
horizon: 3          # the imagined trajectory: the candidate's step and 2 more
rollout: level0     # level0: exact states, the proposer's likeliest valid step; wm: one predicted step (horizon 2)
k_rollout: 4        # greedy proposals per imagined step
goal: level0        # U_goal from: level0 (exact next state), wm_state, wm_head
avoid_cycles: true  # drop actions back to a state this episode has been in
search_width: 4     # beam search on exact states for a plan to the target (0: off)
search_depth: 32    # steps a plan may take
search_budget: 120  # nodes a search may expand
search_cooldown: 3  # after a failed search, decide this many steps by the scored rollouts
search_line_folds: false  # also search every valley/mountain fold on a crease still off target
                          # (learn2fold solve turns it on for a user's CP: agents/solve.py)
