# The seed's drones 0-7 (bench/instances.py THESIS_DRONES) on its oval20 map.
map: ../../tests/data/thesis-maps/oval20.map
robots:
  - {name: d0, start: [14, 1, 0], goal: [1, 25, 6]}
  - {name: d1, start: [1, 1, 0], goal: [14, 25, 6]}
  - {name: d2, start: [1, 25, 6], goal: [14, 1, 0]}
  - {name: d3, start: [14, 25, 6], goal: [1, 1, 0]}
  - {name: d4, start: [1, 1, 6], goal: [14, 25, 0]}
  - {name: d5, start: [14, 1, 6], goal: [1, 25, 0]}
  - {name: d6, start: [7, 1, 0], goal: [8, 25, 6]}
  - {name: d7, start: [8, 25, 0], goal: [7, 1, 6]}
