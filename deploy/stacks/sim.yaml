# The simulated stack in lockstep: plant (ODE) -> estimator -> planner ->
# controller -> plant, and the recorder. deploy/run fills {scenario},
# {recording} and {mode} (empty, or --realtime).
sigint_timeout: 3.0
sigterm_timeout: 2.0
services:
  - name: recorder
    command: [toehold-recorder, -o, "{recording}", "{mode}"]
  - name: plant
    command: [toehold-plant, --scenario, "{scenario}", "{mode}"]
    ends_launch: true
  - name: estimator
    command: [toehold-estimator, "{mode}"]
  - name: planner
    command: [toehold-planner, --scenario, "{scenario}", "{mode}"]
  - name: operator
    command: [toehold-operator, --scenario, "{scenario}", --stay, "{mode}"]
  - name: controller
    command: [toehold-controller, "{mode}"]
