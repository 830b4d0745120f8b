# The seed's drones 0-1 (bench/instances.py THESIS_DRONES) on its random20 map.
map: ../../tests/data/thesis-maps/random20.map
robots:
  - {name: d0, start: [14, 1, 0], goal: [1, 25, 6]}
  - {name: d1, start: [1, 1, 0], goal: [14, 25, 6]}
