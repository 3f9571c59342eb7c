%YAML:1.0
# articulad's default configuration (daemon/config.h). Every field is
# optional; flags override them (articulad --help). Unknown fields are
# refused by name.
rig_id: "virtual-rig"
# The frame source: "sim" is the virtual rig at 200 Hz (the head swaying and
# blinking). Recorded sessions and the V4L2 camera come with later steps.
source: "sim"
sim_seconds: 0          # 0: run until SIGTERM
sim_seed: 1
codec: "ps3+2"          # ps3+2, ps2x3, ps3, gray
# ZeroMQ PUB socket: topic "depth" (docs/FORMATS.md, "Depth field on the wire").
publish_endpoint: "tcp://127.0.0.1:5555"
publish_hwm: 8          # messages queued per subscriber before ZeroMQ drops for it
publish_texture: 0      # 1: the grey texture with each depth field (about 7 MB/s more)
lossless: 0             # 1: every group processed, the source waiting (replay, tests)
status_interval_s: 5    # a status line to the log this often
