# execution=pibt_make_way_unstuck: argmax + PIBT with give way, swap and make way, and a robot
# that has gone in circles for 2 steps off its goal ranks its moves by its BFS distance to its
# goal for that step (greedy PIBT's ranking): the learned argmax where it works (its shorter
# paths), the greedy ranking where it loops. k = 2 beside 4 on POGEMA's 48-agent random maps
# (CSR 0.99 vs 0.98, sum of costs alike).
action_selection: argmax
shield: pibt
temperature: null
stuck_steps: 2
stuck_ranking: distance
stuck_until_goal: null
hold_goal: null
give_way: true
swap: true
make_way: true
