# How a policy's action scores become moves (tokf/rollout/execution.py, Execution). Every key
# null here: the policy file's own execution, changed by execution.<key>=<value>. Any other
# preset is a whole execution: paper sets every key, and the others change what they name.
action_selection: null  # argmax | sample (softmax of scores / temperature, seeded per case)
shield: null            # naive (SPEC §1, the paper's) | pibt (CS-PIBT)
temperature: null       # sampling temperature (1 unless set)
stuck_steps: null       # k: a robot going in circles k steps off its goal re-ranks (stuck_ranking)
stuck_ranking: null     # sample (softmax at temperature; with argmax) | distance (greedy)
stuck_until_goal: null  # true (with stuck_steps): a robot found looping keeps that ranking till home
hold_goal: null         # true: a robot on its goal ranks staying first
give_way: null          # true (pibt): a pushed robot tries every other cell before its pusher's goal
swap: null              # true (pibt): robots that must pass in a corridor back up to a junction
make_way: null          # true (with swap): a pushed robot steps out of its pusher's way
distance_weight: null  # w >= 0: rank by log-probability minus w x each move's BFS distance to the goal
repair_after: null     # n > 0 (pibt): robots not closer to their goals for n steps plan with their neighbours (windowed PBS)
progress_priority: null # w >= 0 (pibt): priority + w x the robot's probability of a move closer to its goal
traffic_weight: null   # w >= 0: rank by distances under traffic prices (crowds, flow against): tokf.world.guidance
traffic_local: null    # true (with traffic_weight): the prices of what the robot's communication component knows
traffic_window: null   # r > 0 (with traffic_weight): each robot prices only the (2r+1)^2 window around it (scales to 10,000 robots)
traffic_blocks: null   # k > 0 (with traffic_window): beyond the window, prices of k x k blocks (the floor's counts, global)
highway_weight: null   # p >= 0: a move against its lane's direction costs p more (crisscross highways, known offline)
