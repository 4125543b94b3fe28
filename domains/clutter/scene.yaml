description: >
  Clutter. The KUKA iiwa of Unpack faces a table with a 3 x 3 block of 5 x 5 cm boxes packed 5 mm
  apart in region1: the green target (10 cm tall) in the middle, its four side neighbours 15 cm
  tall (blue) and the four corner ones 11 cm (orange). Top grasps only. The fingers close along
  one axis, so both side neighbours on that axis must go, and every side neighbour leaves its slot
  between two corner boxes that reach above a short lift. Goal: the target anywhere in region2.

robot:
  urdf: iiwa_gripper
  base_position: [0.0, 0.0, 0.6]

bodies:
  - {name: pedestal, size: [0.2, 0.2, 0.6], position: [0.0, 0.0, 0.3], color: [0.35, 0.35, 0.38]}
  - {name: table, size: [0.5, 0.9, 0.6], position: [0.5, 0.0, 0.3], color: [0.76, 0.6, 0.42]}
  - {name: target, size: [0.05, 0.05, 0.10], position: [0.500, 0.250, 0.650], movable: true, color: [0.1, 0.75, 0.2]}
  - {name: n, size: [0.05, 0.05, 0.15], position: [0.500, 0.305, 0.675], movable: true, color: [0.15, 0.35, 0.9]}
  - {name: s, size: [0.05, 0.05, 0.15], position: [0.500, 0.195, 0.675], movable: true, color: [0.15, 0.35, 0.9]}
  - {name: e, size: [0.05, 0.05, 0.15], position: [0.555, 0.250, 0.675], movable: true, color: [0.15, 0.35, 0.9]}
  - {name: w, size: [0.05, 0.05, 0.15], position: [0.445, 0.250, 0.675], movable: true, color: [0.15, 0.35, 0.9]}
  - {name: ne, size: [0.05, 0.05, 0.11], position: [0.555, 0.305, 0.655], movable: true, color: [0.9, 0.55, 0.15]}
  - {name: nw, size: [0.05, 0.05, 0.11], position: [0.445, 0.305, 0.655], movable: true, color: [0.9, 0.55, 0.15]}
  - {name: se, size: [0.05, 0.05, 0.11], position: [0.555, 0.195, 0.655], movable: true, color: [0.9, 0.55, 0.15]}
  - {name: sw, size: [0.05, 0.05, 0.11], position: [0.445, 0.195, 0.655], movable: true, color: [0.9, 0.55, 0.15]}

regions:
  - {name: region1, support: table, center: [0.5, 0.25], size: [0.3, 0.3]}
  - {name: region2, support: table, center: [0.45, -0.2], size: [0.3, 0.3]}

bindings:
  location_type: location
  location_facts: ["(in {location} {region})"]
  body_facts: ["(at {body} {location})"]
  directions: {pz: "+z"}
  actions:
    pick-up: {kind: pick, body: b, location: l, direction: d}
    put-down: {kind: place, body: b, location: l, direction: d}
