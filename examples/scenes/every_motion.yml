# One obstacle of every motion, as in docs/environment.md.
robot: {start: [-2.5, -2.5, 0.0]}
goal: [2.5, 2.5]
time_limit: 40
arena: [-3.5, -3.5, 3.5, 3.5]
obstacles:
  - shape: {circle: 0.2}
    position: [0.0, 1.5]
    motion: {type: unicycle, speed: 0.8, heading: 0.3, turn_rate: 0.4, bounce: true}
  - shape: {polygon: [[-0.3, -0.2], [0.3, -0.2], [0.3, 0.2], [-0.3, 0.2]]}
    position: [1.0, -2.0]
    motion: {type: waypoints, points: [[1.0, -2.0], [1.0, 2.0], [-1.0, 0.0]], speed: 0.5, at_end: reverse}
  - shape: {circle: 0.3}
    position: [-2.0, 2.0]
    motion: {type: crowd, goal: [2.0, -2.0], preferred_speed: 1.0}
  - shape: {polygon: [[0.0, -0.4], [0.4, 0.3], [-0.4, 0.3]]}
    position: [-1.0, -0.5]
    motion: {type: static}
  - shape: {circle: 0.25}
    position: [3.0, 0.0]
    motion: {type: linear, velocity: [-0.4, 0.1]}
