# COADM training on the multirotor swarm. Table 4 of the paper, with its names;
# --preset paper|demo|smoke scales episodes, stepsize and buffers.
description: "COADM, multirotor, forest"
airframe: ../airframes/multirotor.yaml
scenario: ../scenarios/forest.yaml
# --- Table 4 ---
actor_learning_rate: 0.0003
critic_learning_rate: 0.0003
alpha_learning_rate: 0.0003
agent_num: 7
safety_buffer: 50000
danger_buffer: 50000
network_noise: 0.8
rnn_hidden_dim: 128
qmix_hidden_dim: 128
gamma: 0.99
entropy: 0.2
episodes: 60000
net_update_rate: 0.001
stepsize: 3000000
simulation_stepsize: 0.01
# --- not in Table 4 ---
critic_hidden_dim: 128
batch_size: 256
sequence_length: 8
burn_in: 4
danger_share: 0.3
num_envs: 8
threads: 2
seed: 1
