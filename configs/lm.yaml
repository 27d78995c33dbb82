# LM proposer (agents/proposer, SPEC §8): the default run that makes the shipped checkpoint
# agents/proposer/checkpoints/lm_default.safetensors. Every key is a TrainConfig field
# (agents/proposer/config.py) and can be overridden: learn2fold train lm epochs=2 lr=1e-3
# model
d_model: 64
n_layer: 2
n_head: 2
gnn_layers: 2
mlp_ratio: 2
dropout: 0.0
max_prompt: 64
prompt_tokens: 4
use_prompt: true
use_history: true
# data: expert steps of the train split (feature cache under cache_dir, git-ignored)
cache_dir: data/lm
workers: 2
max_instances: 0
vocab_min_count: 1
negatives: ""
unlikelihood_weight: 0.0
# optimization
epochs: 6
batch_size: 64
lr: 0.002
min_lr_ratio: 0.05
warmup_steps: 200
weight_decay: 0.05
grad_clip: 1.0
max_minutes: 0.0
max_steps: 0
# run
seed: 0
device: cpu
threads: 1
log_every: 50
save_every: 500
val_prompts: 200
progress: true
