# A 8 x 6 m room (6 x 8 m in the paper) with cabinets, boxes, a table, posters, two doors
# and a pillar. Coordinates in metres, z up; walls counter-clockwise around the room.
name: room
description: 8 x 6 m room with furniture, a table and a pillar
wall_height: 2.8
rail_height: 0.9    # dado rail along every wall (0 = none)
walls:
  - from: {x: 0, y: 0}
    to: {x: 8, y: 0}
    items:
      - {kind: poster, at: 1.5, width: 0.6, height: 0.8, bottom: 1.1}
      - {kind: poster, at: 4, width: 1.2, height: 0.8, bottom: 1}
      - {kind: poster, at: 6.4, width: 0.6, height: 0.8, bottom: 1.2}
  - from: {x: 8, y: 0}
    to: {x: 8, y: 6}
    items:
      - {kind: door, at: 1.6}
      - {kind: poster, at: 3.6, width: 0.6, height: 0.8, bottom: 1.1}
      - {kind: poster, at: 4.6, width: 0.5, height: 0.7, bottom: 1.2}
  - from: {x: 8, y: 6}
    to: {x: 0, y: 6}
    items:
      - {kind: poster, at: 1.0, width: 0.7, height: 0.5, bottom: 0.75}
      - {kind: poster, at: 1.8, width: 0.8, height: 0.6, bottom: 1.3}
      - {kind: poster, at: 5.8, width: 0.6, height: 0.8, bottom: 1.1}
      - {kind: poster, at: 7.1, width: 0.5, height: 0.7, bottom: 1.2}
  - from: {x: 0, y: 6}
    to: {x: 0, y: 0}
    items:
      - {kind: poster, at: 0.6, width: 0.5, height: 0.45, bottom: 0.7}
      - {kind: poster, at: 1.5, width: 0.7, height: 0.5, bottom: 1.3}
      - {kind: door, at: 4.5}
floors:
  - {min: {x: 0, y: 0}, max: {x: 8, y: 6}, tile: 0.4}
ceilings:
  - {min: {x: 0, y: 0}, max: {x: 8, y: 6}}
lights:
  - {min: {x: 1.7, y: 0.9}, max: {x: 2.3, y: 2.1}}
  - {min: {x: 1.7, y: 3.9}, max: {x: 2.3, y: 5.1}}
  - {min: {x: 3.7, y: 0.9}, max: {x: 4.3, y: 2.1}}
  - {min: {x: 3.7, y: 3.9}, max: {x: 4.3, y: 5.1}}
  - {min: {x: 5.7, y: 0.9}, max: {x: 6.3, y: 2.1}}
  - {min: {x: 5.7, y: 3.9}, max: {x: 6.3, y: 5.1}}
boxes:
  - {id: pillar, kind: pillar, center: {x: 5.0, y: 3.0}, size: {x: 0.5, y: 0.5, z: 2.8}}
  - {id: table, kind: table, center: {x: 2.8, y: 3.0}, size: {x: 1.4, y: 0.8, z: 0.75}}
  - {id: cabinet1, kind: box, texture: cabinet, center: {x: 0.25, y: 2.6}, size: {x: 0.45, y: 1.2, z: 1.3}}
  - {id: cabinet2, kind: box, texture: cabinet, center: {x: 4.2, y: 5.77}, size: {x: 1.6, y: 0.45, z: 0.9}}
  - {id: box1, kind: box, texture: cardboard, center: {x: 7.6, y: 0.35}, size: {x: 0.6, y: 0.5, z: 0.5}, seed: 1}
  - {id: box2, kind: box, texture: cardboard, center: {x: 7.55, y: 5.5}, size: {x: 0.6, y: 0.7, z: 0.7}, seed: 2}
  - {id: box3, kind: box, texture: cardboard, center: {x: 3.0, y: 0.3}, size: {x: 0.5, y: 0.4, z: 0.45}, yaw_deg: 15, seed: 4}
  - {id: radiator1, kind: box, texture: radiator, center: {x: 2.2, y: 5.95}, size: {x: 1.2, y: 0.08, z: 0.65}}
  - {id: radiator2, kind: box, texture: radiator, center: {x: 5.0, y: 0.05}, size: {x: 1.2, y: 0.08, z: 0.65}}
path:
  speed: 0.2         # m/s (the paper's room run)
  turn_speed: 0.2
  turn_zone: 0.6
  waypoints:
    - {x: 1.2, y: 1.2}
    - {x: 6.8, y: 1.2}
    - {x: 6.8, y: 4.7}
    - {x: 1.4, y: 4.7}
