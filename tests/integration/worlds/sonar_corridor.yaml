# The first straight of the office corridor (conf/worlds/corridor.yaml), cut short for the
# obstacle governor's daemon test (tests/integration/obstacle): 6 m of centre line, 2 m
# wide, an end wall 2 m beyond the route's end, the same doors, posters, lights and cabinet.
name: sonar_corridor
description: office corridor, 2 m wide, 6 m straight centre line
wall_height: 2.6
rail_height: 0.95
walls:
  - from: {x: -1, y: -1}
    to: {x: 8, y: -1}
    items:
      - {kind: poster, at: 1.3, width: 0.25, height: 0.35, bottom: 1.4}
      - {kind: door, at: 2.5}
      - {kind: poster, at: 4.6, width: 0.6, height: 0.8, bottom: 1.1}
      - {kind: door, at: 7}
  - from: {x: 8, y: -1}
    to: {x: 8, y: 1}
    items:
      - {kind: poster, at: 1, width: 0.6, height: 0.8, bottom: 1.1}
  - from: {x: 8, y: 1}
    to: {x: -1, y: 1}
    items:
      - {kind: poster, at: 1.2, width: 0.25, height: 0.35, bottom: 1.4}
      - {kind: door, at: 3}
      - {kind: poster, at: 5.5, width: 0.8, height: 0.6, bottom: 1.2}
      - {kind: poster, at: 7.5, width: 0.6, height: 0.8, bottom: 1.1}
  - from: {x: -1, y: 1}
    to: {x: -1, y: -1}
    items:
      - {kind: poster, at: 1, width: 0.7, height: 0.9, bottom: 1}
floors:
  - {min: {x: -1, y: -1}, max: {x: 8, y: 1}}
ceilings:
  - {min: {x: -1, y: -1}, max: {x: 8, y: 1}}
lights:
  - {min: {x: 0.2, y: -0.6}, max: {x: 0.8, y: 0.6}}
  - {min: {x: 3.2, y: -0.6}, max: {x: 3.8, y: 0.6}}
  - {min: {x: 6.2, y: -0.6}, max: {x: 6.8, y: 0.6}}
boxes:
  - {id: cabinet1, kind: box, texture: cabinet, center: {x: 4.8, y: -0.78}, size: {x: 0.8, y: 0.42, z: 1.1}}
  - {id: radiator4, kind: box, texture: radiator, center: {x: -0.95, y: 0.0}, size: {x: 0.08, y: 1.0, z: 0.65}}
path:
  speed: 0.15
  turn_speed: 0.075
  turn_zone: 1.0
  waypoints:
    - {x: 0, y: 0}
    - {x: 6, y: 0}
