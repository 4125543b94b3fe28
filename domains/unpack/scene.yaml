description: >
  Unpack (IDTMP-NFC, Fig. 1). A KUKA iiwa with a parallel gripper on a pedestal faces a table.
  Three 5x5 cm boxes stand together in region1: the green target (10 cm tall) with a 15 cm (blue)
  and a 20 cm (red) box 5 mm beside it, which block its top grasp. Goal: green anywhere in region2.
  Shortest solution: move red, then blue, then green (6 actions).

robot:
  urdf: iiwa_gripper              # shipped robot (tampkit/world/assets); or a path to a URDF file
  base_position: [0.0, 0.0, 0.6]  # on top of the pedestal

bodies:
  - {name: pedestal, size: [0.2, 0.2, 0.6], position: [0.0, 0.0, 0.3], color: [0.35, 0.35, 0.38]}
  - {name: table, size: [0.5, 0.9, 0.6], position: [0.5, 0.0, 0.3], color: [0.76, 0.6, 0.42]}
  - {name: green, size: [0.05, 0.05, 0.10], position: [0.52, 0.25, 0.65], movable: true, color: [0.1, 0.75, 0.2]}
  - {name: blue, size: [0.05, 0.05, 0.15], position: [0.465, 0.25, 0.675], movable: true, color: [0.15, 0.35, 0.9]}
  - {name: red, size: [0.05, 0.05, 0.20], position: [0.49, 0.195, 0.70], movable: true, color: [0.9, 0.15, 0.15]}

regions:
  - {name: region1, support: table, center: [0.5, 0.25], size: [0.2, 0.2]}
  - {name: region2, support: table, center: [0.45, -0.2], size: [0.3, 0.3]}

bindings:
  location_type: location
  location_facts: ["(in {location} {region})"]   # added for every grid location
  body_facts: ["(at {body} {location})"]         # added for every movable body's start location
  directions: {pz: "+z"}
  actions:
    pick-up: {kind: pick, body: b, location: l, direction: d}
    put-down: {kind: place, body: b, location: l, direction: d}
