# execution=pibt_swap: argmax + PIBT with swap: two robots that must pass each other in a
# corridor one cell wide back up to the nearest junction (LaCAM2's swap) instead of pushing
# each other back and forth. With policy=pibt: greedy PIBT with swap.
action_selection: argmax
shield: pibt
temperature: null
stuck_steps: null
stuck_ranking: null
stuck_until_goal: null
hold_goal: null
give_way: null
swap: true
make_way: null
