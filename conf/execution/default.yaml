# How a policy's action scores become moves (tokf/rollout/execution.py). null: what the policy
# file carries (argmax + naive for the paper's models; PIBT's own for policy=pibt).
action_selection: null   # argmax | sample (softmax of scores / temperature, seeded per case)
shield: null             # naive (SPEC §1, the paper's) | pibt (CS-PIBT)
temperature: null        # sampling temperature (default 1)
stuck_steps: null        # a robot going in circles this many steps off its goal re-ranks (stuck_ranking)
stuck_ranking: null     # sample (softmax at temperature; argmax only) | distance (greedy)
stuck_until_goal: null  # true (with stuck_steps): a robot found looping keeps that ranking till home
hold_goal: null         # true: a robot on its goal ranks staying first (PIBT can still push it)
give_way: null          # true (PIBT): a pushed robot steps anywhere before onto its pusher's goal
swap: null              # true (PIBT): robots that must pass in a corridor back up to a junction
make_way: null          # true (with swap): a pushed robot steps out of its pusher's way
