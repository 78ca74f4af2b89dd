# execution=pibt_make_way_until_goal: pibt_make_way_unstuck (argmax + PIBT with give way, swap
# and make way, greedy ranking for a robot that has gone in circles for 2 steps off its goal),
# and a robot found looping keeps the greedy ranking until it reaches its goal: back on its
# learned ranking it walked back into the loop (inside POGEMA's mazes, two or three robots
# round a corridor's goals). Replayed on the mazes' failures of pibt_make_way_unstuck: 24 agents
# 5/5 solved, 32 and 48 agents CSR 0.94 -> 0.98 and 0.88 -> 0.94.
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
