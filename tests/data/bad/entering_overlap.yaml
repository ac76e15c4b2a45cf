# Valid at load (positions move); the run must stop 'aborted' when agent 3 enters.
name: entering-overlap
seed: 0
duration: 2.0
dt: 0.01
safety_radius: 3.0
agents:
  - {id: 1, role: leader, position: [-10, 0], speed: 30, heading: 0.0, law: constant_turn, turn_rate: 0.0}
  - {id: 2, role: follower, position: [10, 0], speed: 30, heading: 3.14159, law: constant_turn, turn_rate: 0.0}
events:
  # at t = 0.5 agent 1 is at (5, 0): agent 3 at (6, 1) overlaps it
  - {time: 0.5, add: {id: 3, role: follower, position: [6, 1], speed: 10, heading: 1.5708, law: constant_turn, turn_rate: 0.0}}
