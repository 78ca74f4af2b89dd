# execution=sampled_pibt
action_selection: sample
shield: pibt
temperature: null
stuck_steps: null
hold_goal: null
give_way: null
