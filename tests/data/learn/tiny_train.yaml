# Training config of the learning smoke test (tests/rl/learn/learning_test.cpp).
description: "COADM on the tiny open field"
airframe: multirotor
scenario: tiny_open.yaml
agent_num: 2
safety_buffer: 20000
danger_buffer: 20000
rnn_hidden_dim: 64
qmix_hidden_dim: 64
episodes: 100000
stepsize: 400000
net_update_rate: 0.005
batch_size: 256
sequence_length: 8
burn_in: 2
num_envs: 8
threads: 1
learning_starts: 2000
random_steps: 4000
replay_ratio: 8
eval_every: 16000
eval_episodes: 10
log_every_s: 2
seed: 1
network_noise: 0.2
noise_decay_steps: 80000
