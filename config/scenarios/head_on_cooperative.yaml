# Mirrors core.scenarios.paper_scenarios()['head_on_cooperative']; regenerate with
# python -m friwalk_socnav.scenario_files
name: head_on_cooperative
description: Head-on with a cooperative human who gives way by its own opinion dynamics.
duration: 30.0
robot:
  body: friwalk
  start: [-2.5, 0.0, 0.0]
  goal: [2.0, 0.0]
humans:
- body: human1
  model: cooperative
  start: [3.0, 0.1]
  goal: [-4.0, 0.1]
  speed: 0.6
