# Ablation: target-speed generalisation. Train at 20 km/h with PR 0.4 on the ring, then evaluate
# each trained run at other target speeds (cavg eval --set env.target_speed_mps=V into
# RUN/eval_V/); the report gives the % return change against each method's 20 km/h result.
# Values: 30, 40, 60, 80, 100, 120 km/h in m/s.
name: target-speed
scenarios:
  ring:
    config: ../ring-v0.yaml
    set: {traffic.penetration: 0.4, traffic.max_agents: 9, env.target_speed_mps: 5.555555555555555}
methods: [ddpg, ppo, maddpg, mappo, marl_cavg]
seeds: 10
set:
  nn.backend: eigen         # the backend of the committed results (docs/performance.md)
  train.episodes: 100
  eval.episodes: 3
eval:
  key: env.target_speed_mps
  values: [8.333333333333334, 11.11111111111111, 16.666666666666668, 22.22222222222222,
           27.77777777777778, 33.333333333333336]
