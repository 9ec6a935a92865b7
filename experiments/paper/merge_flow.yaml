# A variant of the merge's claim in Flow's merge-benchmark protocol (scenarios.md section 4):
# 0.5 s SUMO steps, 2 per decision, 750 decisions (750 s), no warm-up, so that control starts on an
# empty road and the queue forms under it, against the tables' 300 s human warm-up and 60 s
# window. The humans-only figures of this protocol are scenarios.md section 7's (8.79 m/s,
# 1574 veh/h). Context beside the tables, not a table of the paper.
#   cavg sweep --config experiments/paper/merge_flow.yaml --out sweeps/merge-flow --jobs 2
name: merge-flow
scenarios:
  merge_flow:
    config: ../merge-v2.yaml
    set: {env.warmup_steps: 0, env.sim_step_s: 0.5, env.sims_per_step: 2, env.horizon: 750}
methods: [idm, ddpg, ppo, maddpg, mappo, marl_cavg]
seeds: 10
set:
  nn.backend: eigen         # the backend of the committed results (docs/performance.md)
  train.episodes: 100
  eval.episodes: 3
