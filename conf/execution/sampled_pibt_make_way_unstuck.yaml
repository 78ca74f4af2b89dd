# execution=sampled_pibt_make_way_unstuck: sampled_pibt_make_way (sample + PIBT with give way,
# swap and make way), and a robot that has gone in circles for 4 steps off its goal ranks its
# moves by its BFS distance to its goal for that step (greedy PIBT's ranking): the learned
# ranking where it works, the greedy one where it loops. k = 4 among 2, 3, 4 on POGEMA's
# 16-agent mazes (0.98, 0.97, 0.98: within two episodes of each other).
action_selection: sample
shield: pibt
temperature: null
stuck_steps: 4
stuck_ranking: distance
stuck_until_goal: null
hold_goal: null
give_way: true
swap: true
make_way: true
