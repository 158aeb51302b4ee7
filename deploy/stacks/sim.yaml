# The simulated stack in lockstep: plant (ODE) -> estimator -> planner ->
# controller -> plant, and the recorder. deploy/run fills {scenario},
# {recording}, {mode} (empty, or --realtime) and {pipeline} (empty, or
# --pipeline: the plant steps tick k+1 with tick k-1's command, the
# controller controls the state one tick ahead); without the recorder
# (deploy/run --no-record): record=0, state_readers=1, truth_readers=0,
# operator_readers=2, estimator_readers=2, reference_readers=1,
# command_readers=1, diagnostics_readers=0.
sigint_timeout: 3.0
sigterm_timeout: 2.0
defaults:
  record: "1"
  pipeline: ""            # --pipeline: one tick of actuation delay, the plant overlapping the chain
  duration: "-1"          # simulated seconds; -1: the scenario's
  rt_priority: "0"        # SCHED_FIFO priority of plant, estimator, planner, controller (deploy/run --realtime: 50)
  plant_cpu: "-1"         # CPU the plant is pinned to, chain_cpu the estimator's, planner's and controller's
  chain_cpu: "-1"         # (-1: any; deploy/run --realtime: 1 and 0, so a plant step never holds the chain back)
  state_readers: "2"      # robot_state readers tick 0 waits for: estimator, recorder
  truth_readers: "1"      # ground_truth readers: the recorder
  operator_readers: "3"   # operator_command readers: planner, recorder, plant (OPERATOR_RESUME)
  estimator_readers: "3"  # estimator_state readers its first sample waits for: planner, controller, recorder
  reference_readers: "2"  # planner_reference readers: controller, recorder
  command_readers: "2"    # joint_command readers the first command waits for: plant, recorder
  diagnostics_readers: "1"  # controller_diagnostics readers: the recorder
services:
  - name: recorder
    when: "{record}"
    # The stack runs on when the recorder dies (the launch then exits 1: the recording is incomplete).
    optional: true
    # The file starts with the scenario (its name and YAML text, metadata "toehold.scenario").
    command: [toehold-recorder, -o, "{recording}", --scenario, "{scenario}", "{mode}"]
  - name: plant
    # Tick 0 waits for the estimator and the recorder, so the recording starts at tick 0.
    command: [toehold-plant, --scenario, "{scenario}", --wait-state-readers, "{state_readers}",
              --wait-truth-readers, "{truth_readers}", "--duration={duration}", "{mode}", "{pipeline}",
              "--rt-priority={rt_priority}", "--cpu={plant_cpu}"]
    ends_launch: true
  - name: estimator
    # Started again, its world frame is the planner's: from the planner's last reference (the feet in
    # support), which the planner's writer keeps for it (ctest -R restart_Estimator).
    restart: 3
    # The first sample of each waits for the chain's readers (a reader matched late misses it for good).
    # The scenario's start position sets its world frame (the footsteps and stairs are in the world's).
    command: [toehold-estimator, --scenario, "{scenario}", --wait-readers, "{estimator_readers}", "{mode}",
              "--rt-priority={rt_priority}", "--cpu={chain_cpu}"]
  - name: planner
    # Started again, it takes the robot where it stands (halt) and refuses the operator's commands written
    # before it started (the topic's history, its predecessor's: a START would walk the scenario again).
    # Killed mid-walk, the walk ends there: the new planner halts, the swing foot set down where it is
    # (measured: killed in single support 4 s into walk_flat, both feet flat by 4.5 s, no fall). ctest -R restart_Planner.
    restart: 3
    command: [toehold-planner, --scenario, "{scenario}", --wait-readers, "{reference_readers}", "{mode}",
              "--rt-priority={rt_priority}", "--cpu={chain_cpu}"]
  - name: operator
    # Sends once the planner and the recorder both listen.
    command: [toehold-operator, --scenario, "{scenario}", --stay, --wait-readers, "{operator_readers}", "{mode}"]
  - name: controller
    # A crashed controller is started again and the chain resumes: it keeps no state the robot needs
    # (its tick gates start fresh and take the next tick; lockstep, the plant waits for it). Its commands
    # are refused as a second writer's until the dead one's DDS lease runs out (3 s: loopback.xml).
    # The plant is not restarted: it would start its scenario over (the chain follows a new plant,
    # ctest -R restart_Plant, but the recording would hold two runs; issue 13: restarts).
    restart: 3
    command: [toehold-controller, "{mode}", "{pipeline}", --wait-readers, "{command_readers}",
              --wait-diagnostics-readers, "{diagnostics_readers}", "--rt-priority={rt_priority}", "--cpu={chain_cpu}"]
