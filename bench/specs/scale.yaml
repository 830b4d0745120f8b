# Scale: two MovingAI maps, N = 4..100 agents, the planners a user runs (auto, and mapf by
# name), 5 seeds (seed 0: the first N rows; seed k: N rows drawn with seed k): 500 runs of at
# most 2 s each, in parallel.
name: scale
kind: plan
instances:
  - map: ../../tests/data/movingai/random-32-32-20.map
  - map: ../../tests/data/movingai/warehouse-10-20-10-2-1.map
agents: {from: 4, to: 100, step: 4}
solvers:
  - {solver: auto}
  - {solver: mapf}
seeds: 5
time_limit: 2
