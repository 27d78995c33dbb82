# The graph world model (learn2fold train wm --config configs/wm.yaml [key=value ...]).
# Every field of world_model.train.TrainConfig; docs/design/world-model.md says why.

# data: the data engine's datasets, generated under data_dir/<split> when missing
data_dir: data/wm
train_data: ""          # a dataset directory instead of data_dir/train
val_data: ""            # likewise for data_dir/val
train_transitions: 76000
val_transitions: 30000     # enough for every category (docs/design/world-model.md)
data_seed: 0
data_workers: 2         # processes for generation and featurization

# model
hidden: 32
layers: 3

# optimization
epochs: 10
batch_size: 64
lr: 3.0e-3
min_lr_frac: 0.05
warmup_steps: 200
weight_decay: 0.01
grad_clip: 1.0

# losses (one per head)
w_delta: 1.0
w_mask: 1.0
w_violation: 1.0
w_valid: 1.0
w_reason: 1.0
w_goal: 1.0
mask_pos_weight: 1.0
violation_pos_weight: 1.0

# run
seed: 0
device: auto            # CUDA when present, else CPU
threads: 1              # torch intra-op threads (1: measured fastest on a shared 2-core box)
eval_batch_size: 256
log_every: 50
ckpt_every: 500
stop_after: 0
progress: true
tensorboard: true
export: ""
