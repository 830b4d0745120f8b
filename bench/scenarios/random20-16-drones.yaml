# The seed's drones 0-15 (bench/instances.py THESIS_DRONES) on its random20 map.
map: ../../tests/data/thesis-maps/random20.map
robots:
  - {name: d0, start: [14, 1, 0], goal: [1, 25, 6]}
  - {name: d1, start: [1, 1, 0], goal: [14, 25, 6]}
  - {name: d2, start: [1, 25, 6], goal: [14, 1, 0]}
  - {name: d3, start: [14, 25, 6], goal: [1, 1, 0]}
  - {name: d4, start: [1, 1, 6], goal: [14, 25, 0]}
  - {name: d5, start: [14, 1, 6], goal: [1, 25, 0]}
  - {name: d6, start: [7, 1, 0], goal: [8, 25, 6]}
  - {name: d7, start: [8, 25, 0], goal: [7, 1, 6]}
  - {name: d8, start: [1, 1, 3], goal: [14, 21, 3]}
  - {name: d9, start: [14, 5, 3], goal: [1, 21, 3]}
  - {name: d10, start: [1, 21, 0], goal: [14, 5, 6]}
  - {name: d11, start: [14, 21, 0], goal: [1, 4, 6]}
  - {name: d12, start: [7, 1, 3], goal: [8, 25, 3]}
  - {name: d13, start: [8, 1, 3], goal: [7, 25, 3]}
  - {name: d14, start: [7, 25, 0], goal: [8, 1, 6]}
  - {name: d15, start: [8, 25, 6], goal: [7, 1, 0]}
