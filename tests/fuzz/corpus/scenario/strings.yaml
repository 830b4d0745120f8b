map: tiny.map
robots:
  - {name: r1, start: ['1', true, 0], goal: [3, 2, 0]}
planner: {time_limit: .inf}
