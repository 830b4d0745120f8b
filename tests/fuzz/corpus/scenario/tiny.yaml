map: tiny.map
robots:
  - {name: r1, start: [1, 1, 0], goal: [3, 2, 0]}
  - {name: r2, start: [3, 1, 1], goal: [1, 1, 1]}
