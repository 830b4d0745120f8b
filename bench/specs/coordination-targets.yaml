# The coordination targets beyond six drones: 8 drones on oval20 (auto, and exact for 30 s),
# 16 drones on random20 with m = 3. One run each (the long ones end at their limit).
name: coordination-targets
kind: plan
instances:
  - scenario: ../scenarios/oval20-8-drones.yaml
solvers:
  - {solver: auto, paths: 4}
  - {solver: exact, paths: 4, time_limit: 30}
seeds: 1
time_limit: 20
threads: 0  # every core, one run at a time (bench/run.py: --workers 1), as a timing needs
