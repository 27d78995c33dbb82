# BrickGPT-style rollback baseline (agents/rollback.py) on the LM proposer.
# BrickGPT's own values: temperature 0.6, +0.01 per repeat, at most 2.0, 500 rejections per
# brick, 100 regenerations. Ours are smaller: a Level-0 step and a proposer call cost more
# than a voxel check, and the harness runs thousands of episodes.
temperature: 0.6            # at a state with an empty rejected-set memory
temperature_increase: 0.01  # per action in the state's memory (every repeat of the step)
max_temperature: 2.0
top_p: 1.0                  # BrickGPT samples without a nucleus cut-off
max_rejections: 64          # per step and visit; one more rejection is a dead end
max_regenerations: 10       # truncate-and-regenerate rounds per episode
rollback_to: first          # first: the earliest step the dead end's rejections blame; last: the latest
max_steps: 40               # planned steps, stop included (the harness also cuts at its own limit)
max_proposals: 4000         # proposer calls per episode, all rounds together
