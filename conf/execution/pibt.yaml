# execution=pibt
action_selection: argmax
shield: pibt
temperature: null
stuck_steps: null
hold_goal: null
give_way: null
