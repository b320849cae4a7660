# One policy for any scenario (docs/policy.md, "The general policy"): trained on scenarios drawn
# from the generator (fgw_service/policy/scenarios.py, never the held-out suite's seed) and the
# paper's three, with the topology-independent observation of fgw_service/policy/general.py.
#   fgw-service train configs/general.yaml --out runs/general
name: general
description: a general FGW positioning policy, trained on drawn scenarios at their steady-state horizon
general:
  scenario_seed: 1          # the drawn training scenarios' stream (each env worker its own)
  paper_share: 0.25         # share of episodes on the paper's asymmetric, moving-FAP, two-FAP scenarios
  length_s: null            # null: each scenario's steady-state horizon (300 s, or 200 s past the last arrival)
  validation_seed: 4242     # model selection on scenarios drawn with this seed
  validation_count: 6
training:
  timesteps: 200000
  n_envs: 2
  seed: 0
  checkpoint_every_steps: 25000
  validation: {episodes: 1, first_seed: 1000}
  dqn: {learning_rate: 0.0005, gamma: 0.98, batch_size: 64, buffer_size: 200000, learning_starts: 2000,
        train_freq: 4, gradient_steps: 1, target_update_interval: 2000, exploration_fraction: 0.3,
        exploration_initial_eps: 1.0, exploration_final_eps: 0.05, net_arch: [128, 128], n_steps: 5}
