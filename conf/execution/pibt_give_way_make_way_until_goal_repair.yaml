# + local repair: a robot not closer to its goal for 32 steps and its neighbours (within 4
# cells) plan their next 16 steps together by windowed PBS (tokf.rollout.repair); chosen on
# POGEMA's seed-1 maze episodes (docs/findings.md, "Local repair")
defaults: [pibt_give_way_make_way_until_goal]
repair_after: 32
