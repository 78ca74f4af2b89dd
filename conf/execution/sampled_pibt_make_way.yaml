# execution=sampled_pibt_make_way: sample + PIBT with give_way, swap and make way: a pushed
# robot steps anywhere before onto its pusher's goal (give_way) and out of its pusher's way
# (make_way); robots that must pass in a corridor back up to a junction (swap).
action_selection: sample
shield: pibt
temperature: null
stuck_steps: null
stuck_ranking: null
stuck_until_goal: null
hold_goal: null
give_way: true
swap: true
make_way: true
