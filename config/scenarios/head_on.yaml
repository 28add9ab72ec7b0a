# Mirrors core.scenarios.paper_scenarios()['head_on']; regenerate with
# python -m friwalk_socnav.scenario_files
name: head_on
description: 'Unaware human walking straight at the robot: no cue, the opinion must still commit.'
duration: 30.0
robot:
  body: friwalk
  start: [-2.5, 0.0, 0.0]
  goal: [2.0, 0.0]
humans:
- body: human1
  model: unaware
  start: [3.0, 0.0]
  goal: [-4.0, 0.0]
  speed: 0.6
