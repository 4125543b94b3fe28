description: >
  Regrasp. The iiwa on its pedestal faces a table; a shelf board stands on two posts over the table's
  far half. The parcel (5 x 5 x 16 cm) stands under the board, which leaves no room for a grasp from above:
  it has to be taken from a side (five grasp directions are offered). The goal is a slot on the board
  between two walls, which leave no room for a hand beside the parcel: it can only be lowered in from
  above. Shortest solution: pick it from a side, put it down on the bench, pick it again from above,
  put it in the slot (4 actions).

robot:
  urdf: iiwa_gripper
  base_position: [0.0, 0.0, 0.6]

bodies:
  - {name: pedestal, size: [0.2, 0.2, 0.6], position: [0.0, 0.0, 0.3], color: [0.35, 0.35, 0.38]}
  - {name: table, size: [0.5, 0.9, 0.6], position: [0.5, 0.0, 0.3], color: [0.76, 0.6, 0.42]}
  - {name: board, size: [0.3, 0.4, 0.02], position: [0.59, 0.25, 0.84], color: [0.55, 0.42, 0.3]}
  - {name: post_left, size: [0.03, 0.03, 0.23], position: [0.725, 0.065, 0.715], color: [0.55, 0.42, 0.3]}
  - {name: post_right, size: [0.03, 0.03, 0.23], position: [0.725, 0.435, 0.715], color: [0.55, 0.42, 0.3]}
  - {name: wall_left, size: [0.2, 0.01, 0.12], position: [0.57, 0.19, 0.91], color: [0.5, 0.5, 0.55]}
  - {name: wall_right, size: [0.2, 0.01, 0.12], position: [0.57, 0.31, 0.91], color: [0.5, 0.5, 0.55]}
  - {name: parcel, size: [0.05, 0.05, 0.16], position: [0.5, 0.25, 0.68], movable: true, color: [0.95, 0.55, 0.1]}

regions:
  - {name: start, support: table, center: [0.5, 0.25], size: [0.1, 0.1]}
  - {name: bench, support: table, center: [0.45, -0.2], size: [0.2, 0.2]}
  - {name: shelf, support: board, center: [0.57, 0.25], size: [0.16, 0.02]}

bindings:
  location_type: location
  location_facts: ["(in {location} {region})"]
  body_facts: ["(at {body} {location})"]
  directions: {px: "+x", nx: "-x", py: "+y", ny: "-y", pz: "+z"}
  actions:
    pick-up: {kind: pick, body: b, location: l, direction: d}
    put-down: {kind: place, body: b, location: l, direction: d}
