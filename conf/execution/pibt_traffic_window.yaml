# PIBT over distances under traffic prices that each robot reads only in the 17 x 17 window
# around it (traffic_window 8; beyond the rim, BFS distances): decentralized, and its work grows
# with the robots, not with the map times the goals, so it runs on LoRR's 10,000-robot floors
# within the one-second step. w = 4 as pibt_traffic; the radius chosen on LoRR problems
# generated on the round's maps (docs/selection.md).
defaults: [pibt_traffic]
traffic_window: 8
