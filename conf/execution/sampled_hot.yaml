# execution=sampled_hot: sample at temperature 1.5 + naive shield (SPEC §1). For the paper's
# models: chosen on the cpu valid split for tokf_sage_k3_long as the coolest of T = 0.75, 1,
# 1.5, 2 with success >= 0.90 (0.85 / 0.89 / 0.93 / 0.95; flowtime increase 0.08 / 0.10 /
# 0.20 / 0.52): hotter sampling escapes more naive-shield deadlocks, for longer paths.
action_selection: sample
shield: naive
temperature: 1.5
stuck_steps: null
stuck_ranking: null
stuck_until_goal: null
hold_goal: null
give_way: null
swap: null
make_way: null
