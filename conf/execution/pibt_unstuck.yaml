# execution=pibt_unstuck: argmax + PIBT, and a robot off its goal that has gone in circles for
# 3 steps samples its ranking at temperature 3 instead (the learned ranking's short paths,
# a hot sample's escape from the loops that argmax + PIBT gets caught in)
action_selection: argmax
shield: pibt
temperature: 3.0
stuck_steps: 3
stuck_ranking: null
stuck_until_goal: null
hold_goal: null
give_way: null
swap: null              # true (PIBT): robots that must pass in a corridor back up to a junction
make_way: null
