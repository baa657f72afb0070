# Paper-faithful COADM on either airframe: Table 4 of the paper with its names,
# no demonstrations or behaviour cloning; --preset paper|demo|smoke scales the budget.
description: "COADM, forest (paper-faithful: no demonstrations)"
airframe: multirotor        # the default; --uav fixedwing takes the other block
per_airframe:               # what differs between the airframes
  multirotor:
    airframe: ../airframes/multirotor.yaml
  fixedwing:
    airframe: ../airframes/fixedwing.yaml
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
# hybrid credit allocation (section 5), part of the paper's method
credit_weight: 1.0
credit_rho: 2.0
team_reward: sum         # the paper's Eq. 7
noise_decay_steps: 200000
# environment-information prediction network (section 5): GCN + LSTM over the
# UAV's window of graphs; rewards at the predicted next state, its node
# embedding in the actor's and critics' inputs
predictor: true
predictor_window: 8
predictor_horizon: 1
predictor_gcn_hidden: 16
predictor_lstm_hidden: 16
predictor_learning_rate: 0.001
predictor_buffer: 8192
predictor_batch: 32
predictor_every: 1
predictor_reward: predicted
predictor_embedding: true
