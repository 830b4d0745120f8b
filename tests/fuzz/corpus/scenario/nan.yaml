map: tiny.map
robots:
  - {name: r1, start: [.nan, 1, 0], goal: [3, 2, 0]}
