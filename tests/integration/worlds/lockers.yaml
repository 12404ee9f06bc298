# A test scene for issue 19 points 2-4 (tests/integration/lockers_test.cpp): a 2 m wide L
# corridor whose right turn faces a row of five identical lockers (one seed: the lockers of
# a row are pixel-for-pixel alike, 4 cm apart so the wall shows between them), with two
# identical doors before it, and whose route (6.5 m) ends 1 m in front of a row of four more.
# Walls are listed counter-clockwise around the free space (visible face on their left).
name: lockers
description: L corridor, right turn facing five identical lockers, route ending at a row of lockers
wall_height: 2.6
rail_height: 0.95
walls:
  - from: {x: -1, y: -1}
    to: {x: 5, y: -1}
    items:
      - {kind: poster, at: 1.2, width: 0.6, height: 0.8, bottom: 1.1}
      - {kind: poster, at: 2.6, width: 0.25, height: 0.35, bottom: 1.4}
      - {kind: door, at: 3.9, seed: 4}
  - from: {x: 5, y: -1}
    to: {x: 5, y: -5}
    items:
      - {kind: poster, at: 0.9, width: 0.6, height: 0.8, bottom: 1.1}
      - {kind: door, at: 2.3, seed: 6}
      - {kind: poster, at: 3.5, width: 0.25, height: 0.35, bottom: 1.4}
  - from: {x: 5, y: -5}
    to: {x: 7, y: -5}
  - from: {x: 7, y: -5}
    to: {x: 7, y: 1}
    items:
      - {kind: poster, at: 1.0, width: 0.5, height: 0.7, bottom: 1.2}
      - {kind: poster, at: 2.6, width: 0.8, height: 0.6, bottom: 1.2}
  - from: {x: 7, y: 1}
    to: {x: -1, y: 1}
    items:
      - {kind: door, at: 2.0, seed: 9}
      - {kind: door, at: 3.2, seed: 9}
      - {kind: poster, at: 4.6, width: 0.6, height: 0.8, bottom: 1.1}
      - {kind: poster, at: 6.2, width: 0.8, height: 0.6, bottom: 1.2}
floors:
  - {min: {x: -1, y: -1}, max: {x: 7, y: 1}}
  - {min: {x: 5, y: -5}, max: {x: 7, y: -1}}
ceilings:
  - {min: {x: -1, y: -1}, max: {x: 7, y: 1}}
  - {min: {x: 5, y: -5}, max: {x: 7, y: -1}}
lights:
  - {min: {x: 1.7, y: -0.3}, max: {x: 2.3, y: 0.3}}
  - {min: {x: 4.2, y: -0.3}, max: {x: 4.8, y: 0.3}}
  - {min: {x: 5.7, y: -2.3}, max: {x: 6.3, y: -1.7}}
  - {min: {x: 5.7, y: -4.3}, max: {x: 6.3, y: -3.7}}
boxes:
  # The row the turn faces: five 0.46 m lockers 0.5 m apart against the east wall, one seed.
  - {id: locker1, kind: box, texture: cabinet, center: {x: 6.8, y: 0.75}, size: {x: 0.4, y: 0.46, z: 1.8}, seed: 3}
  - {id: locker2, kind: box, texture: cabinet, center: {x: 6.8, y: 0.25}, size: {x: 0.4, y: 0.46, z: 1.8}, seed: 3}
  - {id: locker3, kind: box, texture: cabinet, center: {x: 6.8, y: -0.25}, size: {x: 0.4, y: 0.46, z: 1.8}, seed: 3}
  - {id: locker4, kind: box, texture: cabinet, center: {x: 6.8, y: -0.75}, size: {x: 0.4, y: 0.46, z: 1.8}, seed: 3}
  - {id: locker5, kind: box, texture: cabinet, center: {x: 6.8, y: -1.25}, size: {x: 0.4, y: 0.46, z: 1.8}, seed: 3}
  # The end wall: four lockers of another seed.
  - {id: end1, kind: box, texture: cabinet, center: {x: 5.25, y: -4.8}, size: {x: 0.46, y: 0.4, z: 1.8}, seed: 5}
  - {id: end2, kind: box, texture: cabinet, center: {x: 5.75, y: -4.8}, size: {x: 0.46, y: 0.4, z: 1.8}, seed: 5}
  - {id: end3, kind: box, texture: cabinet, center: {x: 6.25, y: -4.8}, size: {x: 0.46, y: 0.4, z: 1.8}, seed: 5}
  - {id: end4, kind: box, texture: cabinet, center: {x: 6.75, y: -4.8}, size: {x: 0.46, y: 0.4, z: 1.8}, seed: 5}
path:
  speed: 0.15
  turn_speed: 0.075
  turn_zone: 0.8
  waypoints:
    - {x: 3, y: 0}
    - {x: 6, y: 0}
    - {x: 6, y: -3.5}
