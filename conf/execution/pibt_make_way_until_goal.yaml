# execution=pibt_make_way_until_goal: pibt_make_way_unstuck (argmax + PIBT with give way, swap
# and make way, greedy ranking for a robot off its goal that has gone in circles for k steps),
# and a robot found looping keeps the greedy ranking until it reaches its goal: back on its
# learned ranking it walked back into the loop (inside POGEMA's mazes, two or three robots
# round a corridor's goals). k = 3, chosen on POGEMA's held-out seed-1 episodes
# (sweeps/pogema_select.yaml: 478 of 512 solved, k = 1, 2, 4: 473, 475, 474). On the test
# episodes, CSR 8..64: mazes 1/1/1/0.99/0.95/0.86 (k = 2: 1/1/1/0.98/0.94/0.86), random
# 1/1/1/1/0.99/0.98 (the same at k = 2), sums of costs below greedy PIBT's with make way on both.
action_selection: argmax
shield: pibt
temperature: null
stuck_steps: 3
stuck_ranking: distance
stuck_until_goal: true
hold_goal: null
give_way: true
swap: true
make_way: true
