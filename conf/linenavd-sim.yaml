# linenavd in the simulated world, out of the box: the simulated camera renders the corridor
# from the simulated Pioneer's true pose, and the simulated Pioneer answers ARCOS on a pty,
# so the real ARCOS driver runs (a hardware-in-the-loop bench on one machine).
#   linenavd --config conf/linenavd-sim.yaml
#   linenavctl --socket /tmp/linenavd-sim.sock teach /tmp/rec   (drives the world's path)
#   linenavctl --socket /tmp/linenavd-sim.sock repeat MAP
camera:
  uri: "sim:corridor"
  fps: 30
robot:
  port: "sim:"
  io_thread: {cpu: 1}
navigation:
  bridge_rad: 0.8         # as conf/linenavd.yaml: rotate in place through a loss in a turn
  bridge_s: 12.0
  bridge_keys: 12
control:
  outlier_k: 3.0          # as conf/linenavd.yaml: lines inconsistent with the majority left out
  min_three_view_lines: 8 # fewer three-view lines: eq. (13), blended with I_NN's by two_view_h2
  two_view_h2: 0.25
pipeline:
  lock_memory: false
  threads:
    acquire:  {cpu: 0}
    extract:  {cpu: 0}
    match:    {cpu: 1}
    control:  {cpu: 1}
    watchdog: {cpu: 1}
status:
  socket: /tmp/linenavd-sim.sock
state:
  dir: /tmp/linenavd-sim-state
access:
  path_roots: "/tmp"      # teach and repeat anywhere under /tmp (the default is state.dir)
teach:
  driver: path
log:
  sink: console
  async: false
