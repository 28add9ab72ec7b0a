# Mirrors core.scenarios.paper_scenarios()['head_on_drift_right']; regenerate with
# python -m friwalk_socnav.scenario_files
name: head_on_drift_right
description: 'Head-on, the human drifting toward the robot''s right: z > 0, the robot moves left.'
duration: 30.0
robot:
  body: friwalk
  start: [-2.5, 0.0, 0.0]
  goal: [2.0, 0.0]
humans:
- body: human1
  model: unaware
  start: [3.0, 0.0]
  goal: [-4.0, -1.2]
  speed: 0.6
