# execution=pibt_unstuck_give_way: pibt_unstuck (argmax + PIBT, hot sample when looping), and
# pushed robots give way (see sampled_pibt_give_way)
action_selection: argmax
shield: pibt
temperature: 3.0
stuck_steps: 3
stuck_ranking: null
stuck_until_goal: null
hold_goal: null
give_way: true
swap: null              # true (PIBT): robots that must pass in a corridor back up to a junction
make_way: null
