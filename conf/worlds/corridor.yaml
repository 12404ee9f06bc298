# An office corridor: 34 m of centre line, 2 m wide, two right-angle turns (left, then
# right), doors and posters along both walls, ceiling light panels every 3 m, floor tiles
# and skirting boards. Coordinates in metres, z up; walls are listed counter-clockwise
# around the free space (their visible face is on the left of from -> to).
name: corridor
description: office corridor, 2 m wide, 34 m centre line with a left and a right turn
wall_height: 2.6
rail_height: 0.95    # dado rail along every wall (0 = none)
walls:
  - from: {x: -1, y: -1}
    to: {x: 15, y: -1}
    items:
      - {kind: poster, at: 1.3, width: 0.25, height: 0.35, bottom: 1.4}
      - {kind: poster, at: 8.2, width: 0.25, height: 0.35, bottom: 1.4}
      - {kind: poster, at: 12.7, width: 0.25, height: 0.35, bottom: 1.4}
      - {kind: poster, at: 15.2, width: 0.6, height: 0.8, bottom: 1.1}
      - {kind: door, at: 2.5}
      - {kind: poster, at: 4.6, width: 0.6, height: 0.8, bottom: 1.1}
      - {kind: door, at: 7}
      - {kind: poster, at: 9.3, width: 0.8, height: 0.6, bottom: 1.2}
      - {kind: door, at: 11.5}
      - {kind: poster, at: 13.6, width: 0.6, height: 0.8, bottom: 1.1}
  - from: {x: 15, y: -1}
    to: {x: 15, y: 7}
    items:
      - {kind: poster, at: 3, width: 0.25, height: 0.35, bottom: 1.35}
      - {kind: poster, at: 5.4, width: 0.6, height: 0.8, bottom: 1.1}
      - {kind: poster, at: 7.3, width: 0.6, height: 0.8, bottom: 1.15}
      - {kind: door, at: 1.0}
      - {kind: poster, at: 1.75, width: 0.3, height: 0.4, bottom: 1.3}
      - {kind: poster, at: 0.2, width: 0.25, height: 0.35, bottom: 1.4}
      - {kind: door, at: 4}
      - {kind: poster, at: 6.4, width: 0.8, height: 0.6, bottom: 1.25}
  - from: {x: 15, y: 7}
    to: {x: 27, y: 7}
    items:
      - {kind: poster, at: 1.3, width: 0.25, height: 0.35, bottom: 1.4}
      - {kind: poster, at: 3.7, width: 0.8, height: 0.6, bottom: 1.2}
      - {kind: poster, at: 8.7, width: 0.25, height: 0.35, bottom: 1.4}
      - {kind: poster, at: 11.3, width: 0.6, height: 0.8, bottom: 1.1}
      - {kind: door, at: 2.5}
      - {kind: poster, at: 5, width: 0.6, height: 0.8, bottom: 1.1}
      - {kind: door, at: 7.5, open: true}
      - {kind: poster, at: 10, width: 0.8, height: 0.6, bottom: 1.2}
  - from: {x: 27, y: 7}
    to: {x: 27, y: 9}
    items:
      - {kind: door, at: 1}
      - {kind: poster, at: 1, width: 0.45, height: 0.18, bottom: 2.25}
  - from: {x: 27, y: 9}
    to: {x: 13, y: 9}
    items:
      - {kind: poster, at: 0.6, width: 0.6, height: 0.8, bottom: 1.1}
      - {kind: poster, at: 13, width: 0.8, height: 0.6, bottom: 1.2}
      - {kind: poster, at: 12.3, width: 0.25, height: 0.35, bottom: 1.4}
      - {kind: poster, at: 4.5, width: 0.25, height: 0.35, bottom: 1.4}
      - {kind: poster, at: 10, width: 0.25, height: 0.35, bottom: 1.4}
      - {kind: poster, at: 1.5, width: 0.8, height: 0.6, bottom: 1.2}
      - {kind: door, at: 3.5}
      - {kind: poster, at: 6, width: 0.6, height: 0.8, bottom: 1.1}
      - {kind: door, at: 9}
      - {kind: poster, at: 11.4, width: 0.6, height: 0.8, bottom: 1.1}
  - from: {x: 13, y: 9}
    to: {x: 13, y: 1}
    items:
      - {kind: poster, at: 1.2, width: 0.6, height: 0.8, bottom: 1.1}
      - {kind: poster, at: 3.8, width: 0.8, height: 0.6, bottom: 1.2}
      - {kind: poster, at: 6.1, width: 0.25, height: 0.35, bottom: 1.4}
      - {kind: poster, at: 2.5, width: 0.6, height: 0.8, bottom: 1.1}
      - {kind: door, at: 5}
      - {kind: poster, at: 7, width: 0.5, height: 0.7, bottom: 1.2}
  - from: {x: 13, y: 1}
    to: {x: -1, y: 1}
    items:
      - {kind: poster, at: 4.2, width: 0.25, height: 0.35, bottom: 1.4}
      - {kind: poster, at: 9.2, width: 0.25, height: 0.35, bottom: 1.4}
      - {kind: poster, at: 11, width: 0.6, height: 0.8, bottom: 1.1}
      - {kind: poster, at: 1.3, width: 0.6, height: 0.8, bottom: 1.1}
      - {kind: door, at: 3}
      - {kind: poster, at: 5.5, width: 0.8, height: 0.6, bottom: 1.2}
      - {kind: door, at: 8}
      - {kind: poster, at: 10, width: 0.6, height: 0.8, bottom: 1.1}
      - {kind: door, at: 12, open: true}
  - from: {x: -1, y: 1}
    to: {x: -1, y: -1}
    items:
      - {kind: poster, at: 1, width: 0.7, height: 0.9, bottom: 1}
floors:
  - {min: {x: -1, y: -1}, max: {x: 15, y: 1}}
  - {min: {x: 13, y: 1}, max: {x: 15, y: 9}}
  - {min: {x: 15, y: 7}, max: {x: 27, y: 9}}
ceilings:
  - {min: {x: -1, y: -1}, max: {x: 15, y: 1}}
  - {min: {x: 13, y: 1}, max: {x: 15, y: 9}}
  - {min: {x: 15, y: 7}, max: {x: 27, y: 9}}
lights:
  - {min: {x: 0.2, y: -0.6}, max: {x: 0.8, y: 0.6}}
  - {min: {x: 3.2, y: -0.6}, max: {x: 3.8, y: 0.6}}
  - {min: {x: 6.2, y: -0.6}, max: {x: 6.8, y: 0.6}}
  - {min: {x: 9.2, y: -0.6}, max: {x: 9.8, y: 0.6}}
  - {min: {x: 12.2, y: -0.6}, max: {x: 12.8, y: 0.6}}
  - {min: {x: 13.7, y: -0.3}, max: {x: 14.3, y: 0.3}}
  - {min: {x: 13.4, y: 2.7}, max: {x: 14.6, y: 3.3}}
  - {min: {x: 13.4, y: 5.7}, max: {x: 14.6, y: 6.3}}
  - {min: {x: 13.7, y: 7.7}, max: {x: 14.3, y: 8.3}}
  - {min: {x: 16.7, y: 7.4}, max: {x: 17.3, y: 8.6}}
  - {min: {x: 19.7, y: 7.4}, max: {x: 20.3, y: 8.6}}
  - {min: {x: 22.7, y: 7.4}, max: {x: 23.3, y: 8.6}}
  - {min: {x: 25.7, y: 7.4}, max: {x: 26.3, y: 8.6}}
boxes:
  - {id: cabinet1, kind: box, texture: cabinet, center: {x: 4.8, y: -0.78}, size: {x: 0.8, y: 0.42, z: 1.1}}
  - {id: bin1, kind: box, texture: cabinet, center: {x: 14.7, y: 3.0}, size: {x: 0.35, y: 0.35, z: 0.6}}
  - {id: boxes1, kind: box, texture: cardboard, center: {x: 20.6, y: 8.7}, size: {x: 0.6, y: 0.45, z: 0.5}, seed: 3}
  # Radiators where the corridor meets an end wall.
  - {id: radiator1, kind: box, texture: radiator, center: {x: 14.95, y: -0.72}, size: {x: 0.08, y: 0.45, z: 0.65}}
  - {id: radiator2, kind: box, texture: radiator, center: {x: 14.55, y: 8.95}, size: {x: 0.8, y: 0.08, z: 0.65}}
  - {id: radiator3, kind: box, texture: radiator, center: {x: 26.95, y: 7.3}, size: {x: 0.08, y: 0.4, z: 0.65}}
  - {id: radiator4, kind: box, texture: radiator, center: {x: -0.95, y: 0.0}, size: {x: 0.08, y: 1.0, z: 0.65}}
path:
  speed: 0.15        # m/s on straight parts (the paper's corridor run)
  turn_speed: 0.075  # m/s within turn_zone of a corner
  turn_zone: 1.0
  waypoints:
    - {x: 0, y: 0}
    - {x: 14, y: 0}
    - {x: 14, y: 8}
    - {x: 26, y: 8}
