# @package _global_
# The paper's recipe: SPEC §2's three channels, argmax + naive shield, Li's online expert
# (the stuck state of failed rollouts). The shipped paper models use it.
recipe_suffix: ""
