# Mirrors core.scenarios.paper_scenarios()['two_agents']; regenerate with
# python -m friwalk_socnav.scenario_files
name: two_agents
description: Two walkers, each with an oval around the other and coupled opinions (Fig. 5).
duration: 30.0
robot:
  body: friwalk
  start: [-2.5, 0.0, 0.0]
  goal: [2.5, 0.0]
humans: []
second_agent:
  body: agent
  start: [2.5, 0.05, 3.141592653589793]
  goal: [-2.5, 0.05]
