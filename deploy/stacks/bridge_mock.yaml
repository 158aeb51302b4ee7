# The stack on a robot bridge instead of the plant: toehold-bridge-mock (a
# joint-space model, no simulation cost: what the services see of a real
# robot's bridge) on the wall clock, with estimator, planner, controller,
# operator and the recorder. Swap the bridge's command for a real one.
# Fills {recording} and {duration} (s; 0: until stopped); no ground truth.
# The control services run SCHED_FIFO ({rt_priority}, memory locked) where
# permitted, and say so in one line where not; the recorder does not.
sigint_timeout: 3.0
sigterm_timeout: 2.0
defaults:
  duration: "0"
  scenario: stand
  rt_priority: "50"
  bridge_cpu: "1"         # the bridge on one CPU, the chain on another: neither holds the other back
  chain_cpu: "0"
services:
  - name: recorder
    optional: true
    command: [toehold-recorder, -o, "{recording}", --realtime]
  - name: bridge
    # Tick 0 waits for the estimator and the recorder. Started again when it
    # dies: a restarted bridge does not know what the robot did meanwhile, so
    # it holds joint damping (latched) until the operator resumes
    # (toehold-operator --resume); the chain follows its new robot_state
    # once the dead one's DDS lease (3 s on loopback) has run out.
    restart: 1
    command: [toehold-bridge-mock, --realtime, --wait-state-readers, "2", "--duration={duration}", "--rt-priority={rt_priority}",
              "--cpu={bridge_cpu}"]
    ends_launch: true
  - name: estimator
    command: [toehold-estimator, --realtime, "--rt-priority={rt_priority}", "--cpu={chain_cpu}"]
  - name: planner
    command: [toehold-planner, --scenario, "{scenario}", --realtime, "--rt-priority={rt_priority}", "--cpu={chain_cpu}"]
  - name: controller
    # Started again when it crashes (as in sim.yaml); the bridge meanwhile holds the robot in joint damping
    # (its watchdog) and keeps it there until the operator resumes (toehold-operator --resume).
    restart: 3
    command: [toehold-controller, --realtime, "--rt-priority={rt_priority}", "--cpu={chain_cpu}"]
