# QMIX: recurrent per-agent Q-networks over the discrete actions, monotonic mixer with hypernetworks on the global state, double-Q targets, epsilon-greedy
# (rl/learn/baselines.hpp). A learned baseline of the paper: the same worlds,
# budget presets and training infrastructure as COADM, none of COADM's parts
# (no prediction network, credit allocation, dual pool or expert).
# coadm train --algo qmix uses this file (--uav picks the airframe).
# The levers of the planner-free COADM that are not COADM's own parts are
# shared through this algorithm (marked 'as COADM'): the world and its reward
# (coadm.yaml's scenario of each airframe), the curriculum over obstacle density,
# n-step targets and the exploration schedule's length.
description: "qmix (learned baseline)"
algo: qmix
airframe: multirotor        # the default; --uav fixedwing takes the other block
per_airframe:               # what differs between the airframes
  multirotor:
    airframe: ../airframes/multirotor.yaml
    scenario: ../scenarios/levers/forest-progress-cap.yaml
  fixedwing:
    airframe: ../airframes/fixedwing.yaml
    scenario: ../scenarios/forest.yaml
# --- Table 4, where it applies ---
actor_learning_rate: 0.0003
critic_learning_rate: 0.0003   # the Q-networks' rate (Table 4; 1e-3 tied at 0% on validation seeds: docs/results/baselines-tuning)
agent_num: 7
safety_buffer: 400000      # the one experience pool: as many decisions as COADM's two (a shared lever; Table 4 has 50,000)
rnn_hidden_dim: 128
qmix_hidden_dim: 128
gamma: 0.99
n_step: 5                  # as COADM: 5-step TD targets
episodes: 60000
net_update_rate: 0.001     # tau (the demo preset raises it to 0.005)
stepsize: 3000000
simulation_stepsize: 0.01
# --- as COADM's configuration (not in Table 4) ---
critic_hidden_dim: 128
batch_size: 256
sequence_length: 8
burn_in: 4
num_envs: 8
threads: 2
seed: 1
learning_starts: 4000
eval_every: 50000
eval_episodes: 20          # as COADM: validation episodes per evaluation (model choice)
actor_ema: 0.9995          # as COADM: the weight-averaged actor evaluated beside the live one
team_reward: mean
dual_pool: false
prioritized_replay: false
predictor: false
credit_weight: 0
expert: none
# --- exploration: epsilon-greedy over the 45 discrete actions (rl/discrete_actions.hpp) ---
network_noise: 0
random_steps: 0
epsilon_start: 1.0
epsilon_final: 0.05        # QMIX (Rashid et al. 2018) anneals epsilon 1 -> 0.05
epsilon_decay_steps: 300000   # as COADM: the exploration schedule's length (noise_decay_steps)
# --- as COADM: curriculum over obstacle density (0 -> the scenario's count) ---
curriculum_obstacles: 0
curriculum_steps: 300000
