# execution=sampled_pibt_swap: sample + PIBT with swap and give_way: robots that must pass in a
# corridor back up to a junction (swap), and a pushed robot steps anywhere before onto its
# pusher's goal (give_way)
action_selection: sample
shield: pibt
temperature: null
stuck_steps: null
stuck_ranking: null
stuck_until_goal: null
hold_goal: null
give_way: true
swap: true
make_way: null
