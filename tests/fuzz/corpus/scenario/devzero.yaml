map: /dev/zero
robots:
  - {name: r1, start: [1, 1, 0], goal: [3, 2, 0]}
