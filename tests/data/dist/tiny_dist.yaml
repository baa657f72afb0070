# Training config of the distributed tests (tests/dist/launch_faults_test.cpp,
# tests/cli): COADM on the tiny open field (2 UAVs), small networks,
# checkpoints every 2 s so that a killed cloud always has one to resume from.
description: "COADM on the tiny open field, distributed"
airframe: multirotor
scenario: ../learn/tiny_open.yaml
agent_num: 2
safety_buffer: 20000
danger_buffer: 20000
rnn_hidden_dim: 32
qmix_hidden_dim: 32
critic_hidden_dim: 64
episodes: 100000000
stepsize: 100000000
batch_size: 128
sequence_length: 8
burn_in: 2
num_envs: 2
threads: 1
learning_starts: 500
random_steps: 1000
replay_ratio: 4
eval_every: 0
eval_episodes: 2
log_every_s: 1
checkpoint_every_s: 2
publish_every: 20
seed: 3
