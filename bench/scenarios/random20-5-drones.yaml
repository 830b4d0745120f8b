# The seed's drones 0-4 (bench/instances.py THESIS_DRONES) on its random20 map.
map: ../../tests/data/thesis-maps/random20.map
robots:
  - {name: d0, start: [14, 1, 0], goal: [1, 25, 6]}
  - {name: d1, start: [1, 1, 0], goal: [14, 25, 6]}
  - {name: d2, start: [1, 25, 6], goal: [14, 1, 0]}
  - {name: d3, start: [14, 25, 6], goal: [1, 1, 0]}
  - {name: d4, start: [1, 1, 6], goal: [14, 25, 0]}
