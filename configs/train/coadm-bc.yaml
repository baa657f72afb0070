# COADM-BC: COADM distilled from the PICO planner on either airframe (PICO
# flies the first world decisions, labels every later one, behaviour cloning
# warm-starts and stays in the actor loss). Reported as coadm-bc, never as
# COADM: configs/train/coadm.yaml is COADM with no planner in training.
# Table 4 of the paper, with its names; --preset paper|demo|smoke scales the budget.
description: "COADM-BC (COADM distilled from PICO), forest"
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
network_noise: 0.1        # Table 4 says 0.8 (the -paper config keeps it); after a warm start it crashes the cloned actor
policy_sampling: false    # behaviour: the actor's deterministic action plus network_noise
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
# --- hybrid credit allocation (section 5): local TD loss on each Q_n ---
credit_weight: 1.0
credit_rho: 2.0
team_reward: mean        # sum is the paper's Eq. 7; mean keeps the scale independent of n
# --- the planner's part (what makes this coadm-bc) ---
# The pico planner labels every collected decision with the action it would
# take on the same local observation; its first demo_steps world decisions fly
# the worlds (demonstrations); the actor is warm-started by behaviour cloning
# and keeps a decaying behaviour-cloning term beside the SAC loss.
expert: pico
demo_steps: 40000
bc_pretrain_updates: 2000
bc_weight: 2.5
bc_final_weight: 1.0
bc_decay_steps: 3000000
noise_decay_steps: 500000   # network_noise decays to 0 over these world decisions
learning_starts: 4000
eval_every: 50000
# --- environment-information prediction network (section 5) ---
# GCN + LSTM over each UAV's window of graphs (itself, heard neighbours,
# sensed obstacles), trained online; its prediction feeds the rewards and its
# node embedding the actor's and critics' inputs (--ablate predictor: off)
predictor: true
predictor_window: 8
predictor_horizon: 1
predictor_gcn_hidden: 16
predictor_lstm_hidden: 16
predictor_learning_rate: 0.001
predictor_buffer: 8192
predictor_batch: 32
predictor_every: 1
predictor_reward: predicted   # predicted (the paper) | actual | blend
predictor_reward_blend: 0.5
predictor_embedding: true
