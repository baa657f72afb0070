# COADM on either airframe with no planner anywhere in its training: no expert
# actions, labels, demonstrations or behaviour cloning (coadm-bc.yaml is
# the recipe distilled from PICO). The paper's parts are on: multi-agent SAC
# with the QMIX mixing critic, the prediction network, the hybrid credit
# allocation of the team reward's swarm-level surplus, the dual pool.
# Table 4 of the paper with its names; the levers beyond it are marked and
# measured against their absence in docs/results/planner-free.md.
# --preset paper|demo|smoke scales the budget.
description: "COADM (no planner in training), forest"
airframe: multirotor        # the default; --uav fixedwing takes the other block
per_airframe:               # what differs between the airframes
  multirotor:
    airframe: ../airframes/multirotor.yaml
    scenario: ../scenarios/levers/forest-progress-cap.yaml
  fixedwing:
    airframe: ../airframes/fixedwing.yaml
    scenario: ../scenarios/forest.yaml
# --- Table 4 ---
actor_learning_rate: 0.0003
critic_learning_rate: 0.0003
alpha_learning_rate: 0.0003
agent_num: 7
safety_buffer: 200000    # lever: Table 4 has 50,000; 200,000 decisions each (section 11 of planner-free.md)
danger_buffer: 200000
network_noise: 0.3        # lever: Table 4's 0.8 read as the start of a schedule, here 0.3 (decays below)
rnn_hidden_dim: 128
qmix_hidden_dim: 128
gamma: 0.99
n_step: 5                 # lever: 5-step TD targets (docs/results/planner-free.md, levers)
entropy: 0.2
episodes: 60000
net_update_rate: 0.001    # the demo preset raises it to 0.005 (few updates)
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
noise_decay_steps: 300000 # network_noise decays to 0 over these world decisions
eval_every: 50000
eval_episodes: 20         # validation episodes per evaluation (model choice: actor_best.pt)
actor_ema: 0.9995          # lever: an exponential average of the actor weights, evaluated beside the live actor;
                           # actor_best.pt is the better of the two (docs/results/planner-free.md section 10)
# hybrid credit allocation (section 5): the team reward holds swarm-level
# terms (formation shape, UAV-UAV conflicts, the swarm's arrival; world
# reward keys w_team_*), the LP splits their surplus among the UAVs by their
# critics, a local TD loss fits each Q_n to its share
credit_weight: 1.0
credit_rho: 2.0
team_reward: mean        # sum is the paper's Eq. 7; mean keeps the scale independent of n
# --- levers beyond the paper (no planner in any of them) ---
# curriculum over obstacle density: the training worlds' obstacle count ramps
# from curriculum_obstacles to the scenario's over curriculum_steps world
# decisions; validation flies the scenario's count throughout
curriculum_obstacles: 0
curriculum_steps: 300000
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
