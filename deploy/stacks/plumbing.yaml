# Every service of the stack on one DDS domain (set TOEHOLD_DOMAIN).
services:
  - name: plant
    command: [toehold-plant]
  - name: estimator
    command: [toehold-estimator]
  - name: planner
    command: [toehold-planner]
  - name: controller
    command: [toehold-controller]
  - name: recorder
    command: [toehold-recorder]
