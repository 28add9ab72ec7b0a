# Mirrors core.scenarios.paper_scenarios()['indecisive']; regenerate with
# python -m friwalk_socnav.scenario_files
name: indecisive
description: 'An indecisive human swaying left and right before committing: the robot hesitates, then
  commits as attention rises.'
duration: 30.0
robot:
  body: friwalk
  start: [-2.5, 0.0, 0.0]
  goal: [2.0, 0.0]
humans:
- body: human1
  model: indecisive
  start: [3.0, 0.0]
  goal: [-4.0, 0.0]
  speed: 0.5
  sway: 0.5
  period: 1.2
  commit_time: 4.0
