# 16 drones on random20 with m = 3 candidate paths (the target: under 1 s).
name: coordination-16
kind: plan
instances:
  - scenario: ../scenarios/random20-16-drones.yaml
solvers:
  - {solver: auto, paths: 3}
seeds: 3
time_limit: 20
threads: 0  # every core, one run at a time (bench/run.py: --workers 1), as a timing needs
