# Mirrors core.scenarios.paper_scenarios()['head_on_drift_left']; regenerate with
# python -m friwalk_socnav.scenario_files
name: head_on_drift_left
description: 'Head-on, the human drifting toward the robot''s left: z < 0, the robot moves right.'
duration: 30.0
robot:
  body: friwalk
  start: [-2.5, 0.0, 0.0]
  goal: [2.0, 0.0]
humans:
- body: human1
  model: unaware
  start: [3.0, 0.0]
  goal: [-4.0, 1.2]
  speed: 0.6
