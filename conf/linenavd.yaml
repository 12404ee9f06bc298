# linenavd configuration. Every key is optional; the value shown is the default unless a
# comment says otherwise. Unknown keys, keys given twice, unclosed quotes, non-finite numbers
# (.inf, .nan) and out-of-range values stop the daemon with a message naming the file, the
# line and the key. Units are SI (m, rad, s) unless the name says otherwise. `linenavd --check`
# also checks the device addresses' form without opening anything.

# The values the sections start from: default, or paper (every departure from Bista et al.
# 2016 set back to the paper's value; README "Where linenav departs from the paper" lists them
# with the paper's value and why the default differs; core/profile.hpp). A key written in a
# section wins over the profile, so the departures are written commented out below with their
# default: uncomment one to set it whatever the profile.
profile: default

camera:
  # Device address: aravis:ID-OR-IP, v4l2:/dev/videoN, replay:RECORDING-DIR, sim:WORLD.
  uri: "aravis:192.168.1.10"        # this file targets the robot; default sim:corridor
  width: 640                        # pixels, 16..8192
  height: 480                       # pixels, 16..8192
  fps: 30                           # frames per second requested from the camera, (0, 1000]
  calibration: ""                   # OpenCV calibration YAML; empty = the map's intrinsics
  undistort: true                   # remap frames with the calibration's distortion
  lost_after_s: 1.0                 # no frame for this long = camera lost (E_STOP), (0, 10]

robot:
  port: "/dev/ttyS0"                # /dev/ttyS0, /dev/ttyUSB0, tcp:HOST:PORT, sim:; default sim:
  baud: 9600                        # 9600 19200 38400 57600 115200
  command_period_s: 0.1             # resend the latest velocity at least this often, 0.01..0.5
  link_timeout_s: 0.5               # no SIP for this long = robot link lost, (0, 2] and longer than
                                    # command_period_s (the controller stops by itself after ~2 s)
  reconnect: never                  # never | always
  io_thread: {cpu: 1, priority: 85} # the driver's thread that writes to the robot: pinned, and
                                    # SCHED_FIFO above every pipeline stage (and the watchdog's 80)
                                    # so that no stage can keep the port from being served
                                    # (priority left out: one above the highest stage's)

gamepad:
  device: ""                        # usb:VID:PID, usb:auto, or empty for no gamepad
  max_v: 0.3                        # m/s at full stick, 0..1.2
  max_omega: 0.8                    # rad/s at full stick, 0..5.23

navigation:
  map: ""                           # map directory loaded at start; the daemon waits (paused) for
                                    # `linenavctl resume`; empty = idle
  # min_three_view_matches: 30      # key image criterion of Sec. II-C, 13..10000. The paper's 20 with
                                    # the smoothed descriptors below tracks lines further and gives
                                    # sparser key images (simulated corridor: 55 over 33.5 m, against
                                    # 72 with 30); under motion blur the repeat then sees too few
                                    # matches with I_N at the second corner and is lost
  min_inlier_ratio: 0.5             # trifocal RANSAC inlier ratio criterion, 0..1
  # min_three_view_fraction: 0.6    # 0..1: below min_three_view_matches a frame is a key image only
                                    # once its triplets also fell below this fraction of the lines
                                    # I_k shared with its first successor (a bare wall in a turn would
                                    # make every frame a key image); 0 = the absolute criterion (paper)
  # min_motion_px: 4.0              # px, 0..100: tracked segments that moved less than this (median)
                                    # skip RANSAC, their tensor being ill-conditioned; 0 = always run
                                    # it (paper)
  # rematch_key_lines: true         # match I_k with every frame in full; false = only the lines
                                    # tracked so far ({M_kcc} becomes {M_kcp}, the paper), which loses
                                    # for good a line missed once
  trifocal_threshold_px: 2.0        # px, 0.1..20: RANSAC inlier threshold on the line transfer
                                    # error, in pixels of the map's camera (converted with its fx)
  lost_after_frames: 10             # this many poor frames in a row = localization lost, 1..1000
  min_matches: 8                    # a frame with fewer matches counts as poor, 1..10000
  # bridge_rad: 0.8                 # rad, 0..3.2: a loss of localization while turning first
                                    # rotates in place (v = 0) on the turn's omega for at most this
                                    # angle and bridge_s, re-localizing near the lost place; then
                                    # the loss stands and the robot stops. 0 = stop at once (the
                                    # paper). The simulated corridor's bare first corner with blur
                                    # loses every match for a second (pipeline/map/navigator.hpp)
  bridge_s: 12.0                    # s, 0..60: time bound of that rotation
  bridge_keys: 12                   # key images from I_P on searched while rotating, >= 1;
                                    # the rotation goes the way the map turns over them
                                    # (teach odometry) and stops the robot if the commands
                                    # turned the other way
  # segment_check: true             # initial localization takes the side of the best key image whose
                                    # segment shares more of the frame's lines; false = the neighbour
                                    # with the second-most matches (the paper)
  # initial_agreement: 2            # 1..100 frames in a row initial localization must agree before the
                                    # robot moves; 1 = one frame (the paper)
  # degenerate_hold_s: 2.0          # s, 0..10: a view that cannot steer (degenerate J_a) is driven
                                    # through on the last usable omega this long; 0 = slow down at once
                                    # (the paper has no such case: see control.j_a_min)
  # degenerate_decay_s: 0.5         # s, 0..10: time constant that held omega decays with; 0 = held
  # end_approach: true              # drive on to the last key image's view and stop there
                                    # (false: stop once I_N is the last key image, the paper,
                                    # which leaves the robot up to a key image spacing short)
  # end_slow_m: 1.0                 # m, 0..10: over this much taught distance before the end
                                    # the speed falls linearly to end_speed (0 = the paper's end)
  end_speed: 0.05                   # m/s, 0.005..1.2: speed of the last centimetres
  # ambiguity_ratio: 0.0            # 0..1: a line whose best match has a look-alike elsewhere in
                                    # the image (as plausible in position, descriptor distance
                                    # within 1/ratio of the best) does not vote: rows of lockers,
                                    # identical doors. 0 = every match (the paper). Off by default:
                                    # 0.8 cost the room's offset repeat 1.1 cm of max deviation
                                    # (0.054 against 0.043 m); integration.lockers repeats once
                                    # with 0.8 and once without
  # switch_trial_frames: 6          # >= 0: images a key image switch stays provisional; one whose
                                    # new I_N's matches collapse is taken back. 0 = the paper

features:
  # describe_smoothing_px: 3.0      # Gaussian sigma (px), 0..10, of the image the line band descriptors
                                    # are computed on; 0 = the detected image as is (the paper).
                                    # Blurred or noisy frames then still match sharp key images: in the
                                    # simulated corridor's first corner under blur 0.04 s + noise 2 the
                                    # matches with the nearest key image rise from 17 to 34 a frame.
                                    # The map records the value it was built with and a repeat
                                    # describes its frames with that one (older maps: 0)

matching:
  # three_view_nearest: true        # a three-view match (a, b, c) also needs c to be b's nearest line
                                    # in descriptor distance; false = chained through a alone (the
                                    # paper's Fig. 1). Halves the wrong three-view matches measured on
                                    # the synthetic corridor

control:
  lambda: 1.5                       # IBVS gain of eq. (13)/(14), (0, 100] (0.5 lags so far in the
                                    # simulated room's turns that it loses the key images)
  # h1: 1.0                         # weight of (X_a - X_N) in eq. (14), 0..1 (the paper leaves it
                                    # open; 0.6 with h2 0.4 leads the turns by a key image more:
                                    # the simulated repeats cut the corners 2-4 cm further)
  # h2: 0.0                         # weight of (X_a - X_NN); h1 + h2 must be 1
  epsilon: 0.001                    # keeps J_a +- epsilon away from zero, (0, 1]
  # lateral_gain: 4.0               # 1/s, 0..20: omega += -lateral_gain * e_lat, the tilt of the
                                    # lines along the path (floor-wall edges, rails, tile joints)
                                    # against I_N's; beyond eq. (14), which barely sees a lateral
                                    # offset in a long corridor (control/ibvs_law.hpp). 0 = the
                                    # paper's law exactly
  # outlier_k: 3.0                  # 0..100: lines whose error is more than this many robust
                                    # scales from the rotation of the majority are left out of
                                    # the law (moved furniture, mismatches; control/ibvs_law.hpp).
                                    # 0 = every matched line (the paper)
  # min_three_view_lines: 8         # 3..1000: eq. (14) over the lines matched in I_a, I_N and I_NN
                                    # needs this many; fewer: eq. (13) on I_N's matches. In the
                                    # simulated room's turns with furniture moved a handful of
                                    # three-view lines, one of them on the moved cabinet, turned
                                    # the robot the wrong way. 3 = the paper (any usable set)
  # two_view_h2: 0.25               # 0..1: in that fallback, weight of I_NN's own eq. (13) (its
                                    # two-view matches) against I_N's: the look-ahead of eq. (14)
                                    # kept when three views share too few lines (without it the
                                    # robot lags a key image in the room's turns; 0.5 leads so far
                                    # that it overshoots the room's first turn by 5 cm and spins on
                                    # a key switch in the corridor under blur). 0 = I_N alone
  # j_a_min: 0.1                    # 0..10: |J_a| below this recomputes the law on the lines whose
                                    # error is nearest the median, then on the near-vertical lines,
                                    # before declaring the view degenerate; 0 = eq. (13)/(14) with
                                    # epsilon alone (the paper)
  v_straight: 0.15                  # m/s on straight parts (the paper's corridor speed)
  v_turn: 0.075                     # m/s while turning, <= v_straight
  turn_omega: 0.12                  # |omega| above this (rad/s) means turning, (0, 5.24]
  # turn_exit_fraction: 0.5         # 0..1: the turn ends when |omega| falls below this fraction of
                                    # turn_omega (hysteresis); 1 = one threshold (the paper)
  # turn_hold_s: 3.0                # s, 0..60: a turn lasts at least this long after |omega| last
                                    # exceeded turn_omega (noisy omega in bare corners); 0 = the paper
  max_v: 1.2                        # m/s, Pioneer 3DX limit
  max_omega: 5.23                   # rad/s (300 deg/s), Pioneer 3DX limit
  accel: 0.3                        # m/s^2 ramp on v, (0, 10]
  camera_offset: 0.13               # delta of Fig. 4: camera ahead of the rotation centre, m

obstacle:                           # the obstacle governor of the control stage (control/
                                    # obstacle_governor.hpp): from the Pioneer's sonar and front
                                    # bumpers it only ever lowers the navigator's command; the
                                    # safety gate, watchdog and latches still decide after it
  enabled: true                     # false: the command passes unchanged. true with a robot
                                    # model that has no sonar refuses to start
  slow_distance: 1.2                # m of free way ahead inside the swept corridor below which
                                    # speed is lowered, (0, 5], > stop_distance
  stop_distance: 0.45               # m of free way the robot stops before, plus its reaction
                                    # and braking distance at the speed it has, (0, 5]
  corridor_margin: 0.10             # m beyond the robot's half width either side of the arc it
                                    # drives that counts as in the way, 0..1
  creep_speed: 0.05                 # m/s, the speed near stop_distance while slowing, (0, 1.2]
  deceleration: 0.3                 # m/s^2 the robot brakes with, (0, 10]
  reaction_time: 0.35               # s driven before braking starts (sonar refresh + control
                                    # period), 0..2
  resume_distance: 0.20             # m beyond stop_distance the way must be free to count as
                                    # clear after a stop (no chatter at the threshold), 0..5
  resume_delay_s: 2.0               # s the way must stay clear (bumpers released) before the
                                    # robot moves again, 0..600
  resume_accel: 0.3                 # m/s^2, the ramp of the speed after a stop, (0, 10]
  rotate_margin: 0.10               # m beyond the robot's radius that must be free to rotate in
                                    # place, 0..2
  silent_timeout_s: 1.0             # s without a usable reading from any front sonar (off, dead,
                                    # only garbage): the robot is stopped, (0, 10]
  cone_spread: 0.5                  # fraction of the half beam width an echo is spread over
                                    # (the object may be anywhere in the beam), 0..1

pipeline:
  deadline_s: 0.1666667             # capture time + this = deadline of a command (6 Hz), 0.01..2
  stall_s: 0.5                      # a stage silent this long latches E_STOP, (0, 5]
  max_consecutive_misses: 3         # this many missed deadlines in a row latch E_STOP, 1..1000
  lost_latch_s: 1.0                 # localization lost this long latches E_STOP, 0..10 s; a loss that
                                    # initial localization regains sooner only stops the robot (zero
                                    # velocity at once) and is counted in status (0 = latch at once)
  ring_capacity: 8                  # items per inter-stage ring, power of two 2..1024
  frame_pool_slots: 16              # preallocated image buffers, 2..256
  lock_memory: true                 # mlockall at start (falls back with a warning)
  watchdog_hz: 100                  # watchdog wake-up rate, 10..1000
  threads:                          # per stage: cpu to pin to (one this machine has: 0..N-1),
                                    # SCHED_FIFO priority 1..99
    acquire:  {cpu: 0, priority: 60}
    extract:  {cpu: 0, priority: 50}
    match:    {cpu: 1, priority: 50}
    control:  {cpu: 1, priority: 70}
    watchdog: {cpu: 1, priority: 80}

status:
  socket: /run/linenav/linenavd.sock  # Unix socket for linenavctl (JSON lines)
  socket_mode: "0666"               # octal: who can open the socket may read the status and stop
                                    # the robot (estop); moving it needs an operator (access:)
  max_clients: 32                   # connections at once, 1..1024; a new one closes the one idle
                                    # longest, so an estop always gets in
  idle_timeout_s: 10                # a connection silent this long is closed, 0.1..3600

view:                               # live view while repeating: the camera frame with its segments,
                                    # the lines matched to I_N (green) and I_NN (blue), the key
                                    # images beside it; MJPEG over HTTP (a browser, `ffplay`,
                                    # `linenavctl view`); drawn only while a viewer is connected
  enabled: false                    # serve it at all
  bind: 127.0.0.1                   # IPv4 address to listen on; anything but loopback shows the
                                    # camera to the network, unauthenticated
  port: 8090                        # http://BIND:PORT/ (stream), /frame.jpg (one frame); 0..65535,
                                    # 0 = any free port (logged, and printed by `linenavctl view`)
  max_fps: 10                       # frames drawn and encoded per second at most, (0, 60]
  max_clients: 4                    # viewers at once, 1..64; one more is answered 503
  jpeg_quality: 75                  # 1..100
  client_timeout_s: 5               # a viewer that takes no byte for this long is dropped, 0.1..600

access:                             # status, watch and estop: anyone who can open the socket
  operator_user: root               # this user (a name or a uid) may also release, idle, teach,
                                    # repeat and resume; "" = none
  operator_group: linenav           # and so may the members of this group; "" = none
  owner_is_operator: true           # and the daemon's own user (who could stop it anyway)
  path_roots: ""                    # teach DIR and repeat MAP must lie inside one of these
                                    # directories (colon-separated, symbolic links resolved);
                                    # "" = state.dir

state:
  dir: /var/lib/linenav             # a latched e-stop is kept here (estop.json) across restarts,
                                    # and armed.json exists while the robot is commanded to move
                                    # (a daemon that finds it starts latched: unclean_restart);
                                    # empty = not kept
  runs_kept: 20                     # every repeat leaves dir/runs/<date-time>/ (frame trace,
                                    # odometry, latches, config, map id; `linenav run show`);
                                    # the newest this many are kept, 0 = none
  run_max_frames: 54000             # frames traced per run (30 min at 30 fps: 19 MB reserved
                                    # while repeating, about 13 MB on disk); further frames
                                    # are counted only

teach:
  driver: gamepad                   # gamepad | path (scripted: follows the simulated world's path)
  record_hz: 10                     # frames written per second while teaching, (0, camera.fps]

log:
  level: info                       # trace debug info warn error critical off
  sink: auto                        # auto (journal under systemd, else console) | console | journal
  file: ""                          # optional rotating log file
  file_max_mb: 10                   # rotate at this size, 1..1024
  file_count: 3                     # files kept, 1..100
  async: true                       # log through a background thread
