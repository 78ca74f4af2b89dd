# execution=paper
action_selection: argmax
shield: naive
temperature: null
stuck_steps: null
stuck_ranking: null
stuck_until_goal: null
hold_goal: null
give_way: null
swap: null              # true (PIBT): robots that must pass in a corridor back up to a junction
make_way: null
