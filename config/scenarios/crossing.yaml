# Mirrors core.scenarios.paper_scenarios()['crossing']; regenerate with
# python -m friwalk_socnav.scenario_files
name: crossing
description: 'A human crossing the robot''s path from its right: the robot passes behind.'
duration: 30.0
robot:
  body: friwalk
  start: [-2.5, 0.0, 0.0]
  goal: [2.0, 0.0]
humans:
- body: human1
  model: crossing
  point: [0.0, 0.0]
  heading: 1.5707963267948966
  speed: 0.5
  lead_time: 5.25
