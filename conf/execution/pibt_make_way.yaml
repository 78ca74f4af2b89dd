# execution=pibt_make_way: argmax + PIBT with swap and make way: robots that must pass in a
# corridor back up to a junction (swap), and a pushed robot steps out of its pusher's way
# (make_way) instead of back into the corridor, which ends swap's own loop at a junction.
# With policy=pibt: greedy PIBT with swap and make way (POGEMA mazes, 32 agents: CSR 0.98;
# with swap alone 0.46).
action_selection: argmax
shield: pibt
temperature: null
stuck_steps: null
stuck_ranking: null
stuck_until_goal: null
hold_goal: null
give_way: null
swap: true
make_way: true
