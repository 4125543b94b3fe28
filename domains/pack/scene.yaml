description: >
  Pack. The iiwa on its pedestal faces a table. Six 5 x 5 x 6 cm boxes stand in a row of two on the
  table's left half (region shelf); the goal is all six in the tray region on the right half, one box per
  location (the domain tracks which locations are occupied). Shortest solution: 12 actions (pick and
  place each box once). At resolution=0.1 the tray has 9 locations, far enough apart for a 5 cm box
  and the fingers; at finer resolutions neighbouring locations are closer than a box is wide, the
  motion checker refuses the overlapping placements and IDTMP learns to avoid them.

robot:
  urdf: iiwa_gripper
  base_position: [0.0, 0.0, 0.6]

bodies:
  - {name: pedestal, size: [0.2, 0.2, 0.6], position: [0.0, 0.0, 0.3], color: [0.35, 0.35, 0.38]}
  - {name: table, size: [0.5, 0.9, 0.6], position: [0.5, 0.0, 0.3], color: [0.76, 0.6, 0.42]}
  - {name: b1, size: [0.05, 0.05, 0.06], position: [0.4, 0.15, 0.63], movable: true, color: [0.9, 0.15, 0.15]}
  - {name: b2, size: [0.05, 0.05, 0.06], position: [0.5, 0.15, 0.63], movable: true, color: [0.15, 0.35, 0.9]}
  - {name: b3, size: [0.05, 0.05, 0.06], position: [0.6, 0.15, 0.63], movable: true, color: [0.1, 0.75, 0.2]}
  - {name: b4, size: [0.05, 0.05, 0.06], position: [0.4, 0.25, 0.63], movable: true, color: [0.95, 0.8, 0.1]}
  - {name: b5, size: [0.05, 0.05, 0.06], position: [0.5, 0.25, 0.63], movable: true, color: [0.6, 0.2, 0.8]}
  - {name: b6, size: [0.05, 0.05, 0.06], position: [0.6, 0.25, 0.63], movable: true, color: [0.1, 0.75, 0.8]}

regions:
  - {name: shelf, support: table, center: [0.5, 0.2], size: [0.3, 0.2]}
  - {name: tray, support: table, center: [0.5, -0.2], size: [0.3, 0.3]}

bindings:
  location_type: location
  location_facts: ["(in {location} {region})"]
  body_facts: ["(at {body} {location})", "(occupied {location})"]
  directions: {pz: "+z"}
  actions:
    pick-up: {kind: pick, body: b, location: l, direction: d}
    put-down: {kind: place, body: b, location: l, direction: d}
