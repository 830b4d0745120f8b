# The first N rows of MovingAI random-1 scenarios (seed 0 is the first N rows), m = 4, auto.
name: movingai
kind: plan
instances:
  - map: ../../tests/data/movingai/random-32-32-20.map
  - map: ../../tests/data/movingai/warehouse-10-20-10-2-1.map
agents: [10, 20, 50, 100]
solvers:
  - {solver: auto, paths: 4}
seeds: 1
time_limit: 20
threads: 0  # every core, one run at a time (bench/run.py: --workers 1), as a timing needs
