# The seed's drone instances (bench/scenarios: drones S[k] -> G[k] on its 16x27x7 maps) for
# n = 2..6 and m = 1..4 candidate paths. The instance does not depend on the seed: the three
# seeds are three repetitions, and the table takes the median time.
name: coordination
kind: plan
instances:
  - scenario: ../scenarios/random20-[2-6]-drones.yaml
  - scenario: ../scenarios/oval20-[2-6]-drones.yaml
solvers:
  - {solver: auto, paths: 1}
  - {solver: auto, paths: 2}
  - {solver: auto, paths: 3}
  - {solver: auto, paths: 4}
seeds: 3
time_limit: 20
threads: 0  # every core, one run at a time (bench/run.py: --workers 1), as a timing needs
