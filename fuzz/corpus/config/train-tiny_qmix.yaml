# Learning smoke test of qmix (tests/rl/learn/baselines_learning_test.cpp).
description: "qmix on the tiny open field"
algo: qmix
airframe: multirotor
scenario: tiny_open.yaml
agent_num: 2
safety_buffer: 20000
danger_buffer: 20000
dual_pool: false
prioritized_replay: false
predictor: false
rnn_hidden_dim: 64
qmix_hidden_dim: 64
critic_learning_rate: 0.001
episodes: 100000
stepsize: 400000
net_update_rate: 0.01
batch_size: 256
sequence_length: 8
burn_in: 2
num_envs: 8
threads: 1
learning_starts: 2000
random_steps: 0
network_noise: 0
epsilon_start: 1.0
epsilon_final: 0.05
epsilon_decay_steps: 20000
replay_ratio: 8
eval_every: 16000
eval_episodes: 10
log_every_s: 2
seed: 1
# epsilon over 20,000 decisions and tau 0.01: first success at 80-160k decisions on seeds 1-3
# (40,000 and 0.005 succeeded at one evaluation of ten, seed 1 only at 144k)
