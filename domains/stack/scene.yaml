description: >
  Stack (blocksworld as TAMP). The KUKA iiwa of Unpack faces a table with three 5 cm boxes in
  region1: c stands on a, b beside them. Each box carries a small region on its top face, which
  moves with the box. Goal: the tower a-b-c in region2 (a at the bottom), 8 actions.

robot:
  urdf: iiwa_gripper
  base_position: [0.0, 0.0, 0.6]

bodies:
  - {name: pedestal, size: [0.2, 0.2, 0.6], position: [0.0, 0.0, 0.3], color: [0.35, 0.35, 0.38]}
  - {name: table, size: [0.5, 0.9, 0.6], position: [0.5, 0.0, 0.3], color: [0.76, 0.6, 0.42]}
  - {name: a, size: [0.05, 0.05, 0.05], position: [0.5, 0.2, 0.625], movable: true, color: [0.9, 0.15, 0.15]}
  - {name: c, size: [0.05, 0.05, 0.05], position: [0.5, 0.2, 0.6751], movable: true, color: [0.15, 0.35, 0.9]}
  - {name: b, size: [0.05, 0.05, 0.05], position: [0.5, 0.32, 0.625], movable: true, color: [0.1, 0.75, 0.2]}

regions:
  - {name: region1, support: table, center: [0.5, 0.25], size: [0.3, 0.3]}
  - {name: region2, support: table, center: [0.45, -0.2], size: [0.2, 0.2]}
  - {name: top-a, support: a, size: [0.01, 0.01]}     # one location, at the centre of the top face
  - {name: top-b, support: b, size: [0.01, 0.01]}
  - {name: top-c, support: c, size: [0.01, 0.01]}

bindings:
  location_type: location
  location_facts: ["(in {location} {region})"]
  body_facts: ["(at {body} {location})"]
  directions: {pz: "+z"}
  actions:
    pick-up: {kind: pick, body: b, location: l, direction: d}
    put-down: {kind: place, body: b, location: l, direction: d}
