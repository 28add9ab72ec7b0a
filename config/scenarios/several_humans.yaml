# Mirrors core.scenarios.paper_scenarios()['several_humans']; regenerate with
# python -m friwalk_socnav.scenario_files
name: several_humans
description: 'Three humans: one vortex each, the opinion about the closest.'
duration: 40.0
robot:
  body: friwalk
  start: [-3.0, 0.0, 0.0]
  goal: [3.0, 0.0]
humans:
- body: human1
  model: unaware
  start: [3.0, 0.3]
  goal: [-4.0, 0.3]
  speed: 0.5
- body: human2
  model: crossing
  point: [1.5, 0.0]
  heading: -1.5707963267948966
  speed: 0.4
  lead_time: 9.0
- body: human3
  model: unaware
  start: [5.0, -2.0]
  goal: [-4.0, 1.5]
  speed: 0.6
