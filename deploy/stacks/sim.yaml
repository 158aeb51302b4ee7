# The simulated stack in lockstep: plant (ODE) -> estimator -> planner ->
# controller -> plant, and the recorder. deploy/run fills {scenario},
# {recording} and {mode} (empty, or --realtime).
sigint_timeout: 3.0
sigterm_timeout: 2.0
services:
  - name: recorder
    command: [toehold-recorder, -o, "{recording}", "{mode}"]
  - name: plant
    # Tick 0 waits for the estimator and the recorder, so the recording starts at tick 0.
    command: [toehold-plant, --scenario, "{scenario}", --wait-state-readers, "2", --wait-truth-readers, "1", "{mode}"]
    ends_launch: true
  - name: estimator
    command: [toehold-estimator, "{mode}"]
  - name: planner
    command: [toehold-planner, --scenario, "{scenario}", "{mode}"]
  - name: operator
    # Sends once the planner and the recorder both listen.
    command: [toehold-operator, --scenario, "{scenario}", --stay, --wait-readers, "2", "{mode}"]
  - name: controller
    command: [toehold-controller, "{mode}"]
