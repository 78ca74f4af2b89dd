# The paper's execution: the best-scored move, the world's shield (SPEC §1), nothing else. Every
# key is set here, so every preset built on this one is a whole execution; default.yaml (all
# null) is the policy file's own.
action_selection: argmax
shield: naive
temperature: 1.0
stuck_steps: 0
stuck_ranking: sample
stuck_until_goal: false
hold_goal: false
give_way: false
swap: false
make_way: false
distance_weight: 0.0
repair_after: 0
progress_priority: 0.0
traffic_weight: 0.0
traffic_local: false
traffic_window: 0
traffic_blocks: 0
highway_weight: 0.0
