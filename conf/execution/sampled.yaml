# execution=sampled
action_selection: sample
shield: naive
temperature: null
stuck_steps: null
hold_goal: null
give_way: null
