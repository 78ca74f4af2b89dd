# execution=pibt_make_way_until_goal: pibt_make_way_unstuck (argmax + PIBT with give way, swap
# and make way, greedy ranking for a robot that has gone in circles for 2 steps off its goal),
# and a robot found looping keeps the greedy ranking until it reaches its goal: back on its
# learned ranking it walked back into the loop (inside POGEMA's mazes, two or three robots
# round a corridor's goals). POGEMA mazes CSR 8..64: 1/1/1/0.98/0.94/0.86 (pibt_make_way_unstuck
# 1/1/0.96/0.94/0.88/0.77), random 1/1/1/1/0.99/0.98 (the same but 0.99 at 32), sums of costs
# on the random maps 0-3% above pibt_make_way_unstuck's; below greedy PIBT's with make way on both.
action_selection: argmax
shield: pibt
temperature: null
stuck_steps: 2
stuck_ranking: distance
stuck_until_goal: true
hold_goal: null
give_way: true
swap: true
make_way: true
