# The seed's "doughnut" (§4.1, video [3]): a wall splits the room in two and a hole in its
# middle lets one drone through at a time. Four drones cross to the far corners.
map: doughnut.map
robots:
  - {name: cf1, start: [1, 1, 0], goal: [7, 11, 2]}
  - {name: cf2, start: [7, 1, 0], goal: [1, 11, 2]}
  - {name: cf3, start: [1, 1, 2], goal: [7, 11, 0]}
  - {name: cf4, start: [7, 1, 2], goal: [1, 11, 0]}
planner:
  paths: 4
  penalty: 2
