# Learn2Fold MPC planner (agents/mpc.py, paper §3.4). Tuned on val only.
k: 8                # candidates per round (nucleus samples, duplicates merged)
temperature: 1.0
top_p: 0.95
lambda_goal: 4.0    # weight of U_goal, the goal distance after the step
lambda_cst: 0.5     # weight of log(eps + 1 - max violation)
epsilon: 0.05
tau: -8.0           # re-sample when the best score is under this
top_m: 3            # edges banned per re-sampling round (highest predicted violation)
max_resample: 3
horizon: 1          # 1, or 2 (one imagined step past Level-0's exact next state)
k_rollout: 4
goal: level0        # U_goal from: level0 (exact next state), wm_state, wm_head
