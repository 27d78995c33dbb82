# RL baselines (agents/rl, SPEC §9): PPO / MaskablePPO with the graph features extractor,
# one goal-conditioned policy per tier.
#   learn2fold train rl --algo {ppo,maskable_ppo} --tier {simple,intermediate,complex} [key=value ...]
# Keys at the top level apply to every run; a tier's section below overrides them; command-line
# key=value overrides win over both. Every key is a field of agents.rl.config.RLConfig.

# tasks
split: train
max_instances: 0        # 0: every training instance of the tier; N: N of them, spread over its categories
expert_starts: 0.5      # share of training episodes that start on an expert state (reverse curriculum)

# env
ops: []                 # [] = all 14 ops
angles: [180]           # fold angles the policy may choose (every OrigamiCode model is flat)
goal_conditioned: true  # the target angles α* per edge are in the observation
step_cost: 0.01
invalid_penalty: 0.05

# network: agents.sb3_graph.OrigamiGraphExtractor, then actor / critic MLPs
hidden: 64
layers: 2
per_edge: 4
net_arch: [128]

# PPO (shared by ppo and maskable_ppo)
n_envs: 4
n_steps: 128
batch_size: 64
n_epochs: 10
learning_rate: 0.001
gamma: 0.95
gae_lambda: 0.95
clip_range: 0.2
ent_coef: 0.01
vf_coef: 0.5
max_grad_norm: 0.5

# run
seed: 0
device: cpu
threads: 1
vec_env: dummy          # subproc on a machine with cores to spare
max_minutes: 0          # 0: no wall-clock limit
save_every: 10000
eval_split: val
eval_episodes: 20

tiers:
  # caps: the largest CP of the tier in release v2 (edges), rounded up; n_max = e_max is safe
  # (a connected CP with a face has no more vertices than edges)
  simple:               # largest: 102 edges; expert programs up to 17 folds
    n_max: 104
    e_max: 104
    max_episode_steps: 24
    total_timesteps: 100000
  intermediate:         # largest: 140 edges; up to 17 folds
    n_max: 144
    e_max: 144
    max_episode_steps: 24
    total_timesteps: 100000
  complex:              # largest: 322 edges; up to 25 folds
    n_max: 328
    e_max: 328
    max_episode_steps: 32
    per_edge: 2
    total_timesteps: 100000
