# execution=pibt_hold: argmax + PIBT, and a robot on its goal ranks staying first (a robot
# with a higher priority can still push it away)
action_selection: argmax
shield: pibt
temperature: null
stuck_steps: null
stuck_ranking: null
stuck_until_goal: null
hold_goal: true
give_way: null
swap: null              # true (PIBT): robots that must pass in a corridor back up to a junction
make_way: null
