# execution=sampled_pibt_give_way: sample + PIBT, and a robot pushed by another steps anywhere
# before onto the pusher's goal: two robots whose ways home cross each other's goals then stop
# pushing each other onto them in turn (the livelock behind most failures at 48-64 agents)
action_selection: sample
shield: pibt
temperature: null
stuck_steps: null
stuck_ranking: null
stuck_until_goal: null
hold_goal: null
give_way: true
swap: null              # true (PIBT): robots that must pass in a corridor back up to a junction
make_way: null
